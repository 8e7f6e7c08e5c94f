#include "tools/demos/robot_log_demos.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/lcm_event_log.h"
#include "lcmtypes/ddpgfd_msgs/robot_state_t.hpp"
#include "lcmtypes/ddpgfd_msgs/scene_state_t.hpp"
#include "lcmtypes/message_checks.h"
#include "sim/insertion_env.h"
#include "sim/trajectory_follower.h"

namespace ddpgfd::demos {

namespace {

constexpr double kMovingSpeed = 0.02;  // rad/s: the arm is being moved

struct Segment {
  sim::InsertionEnv::SocketPose socket;
  std::vector<ddpgfd_msgs::robot_state_t> states;
};

template <typename T>
T Decode(const LcmEventLogReader::Event& e, const std::string& path) {
  const auto check = lcmtypes::CheckEncoded<T>(e.data.data(), e.data.size());
  if (check != lcmtypes::CheckResult::kOk) {
    throw StartupError("demos: " + path + ": event " + std::to_string(e.number) + " (byte " + std::to_string(e.offset) +
                       ") on " + e.channel + " is not a valid " + lcmtypes::FullTypeName<T>() + " (" +
                       lcmtypes::ToString(check) + ")");
  }
  T m;
  m.decode(e.data.data(), 0, static_cast<int>(e.data.size()));
  return m;
}

sim::InsertionEnv::MeasuredArm Arm(const ddpgfd_msgs::robot_state_t& s) {
  sim::InsertionEnv::MeasuredArm arm;
  std::copy(std::begin(s.q), std::end(s.q), arm.q.begin());
  std::copy(std::begin(s.qd), std::end(s.qd), arm.qd.begin());
  std::copy(std::begin(s.tau), std::end(s.tau), arm.tau.begin());
  return arm;
}

double Speed(const ddpgfd_msgs::robot_state_t& s) {
  double m = 0;
  for (double v : s.qd) m = std::max(m, std::abs(v));
  return m;
}

// The recorded state nearest to `utime` at or after index `from` (states in time order).
size_t Nearest(const std::vector<ddpgfd_msgs::robot_state_t>& states, size_t from, int64_t utime) {
  size_t i = from;
  while (i + 1 < states.size() && states[i + 1].utime <= utime) ++i;
  if (i + 1 < states.size() && states[i + 1].utime - utime < utime - states[i].utime) ++i;
  return i;
}

}  // namespace

core::DemoSet DemosFromRobotLog(const std::string& path, const std::string& task, RobotLogSummary* summary_out) {
  RobotLogSummary summary;
  std::vector<Segment> segments;
  {
    LcmEventLogReader reader(path);
    LcmEventLogReader::Event e;
    bool have_scene = false;
    int64_t scene_reset = -1, scene_session = -1;
    while (true) {
      const auto r = reader.Next(&e);
      if (r == LcmEventLogReader::Result::kEnd) break;
      if (r == LcmEventLogReader::Result::kTruncated) {
        throw StartupError("demos: " + path + ": truncated at byte " + std::to_string(reader.offset()) + " of " +
                           std::to_string(reader.file_size()) + " (an event runs past the end of the file)");
      }
      if (r == LcmEventLogReader::Result::kCorrupt) {
        throw StartupError("demos: " + path + ": not an LCM event log, or corrupt at byte " + std::to_string(reader.offset()));
      }
      ++summary.events;
      if (e.channel == "SCENE_STATE") {
        const auto m = Decode<ddpgfd_msgs::scene_state_t>(e, path);
        ++summary.scene_states;
        if (!have_scene || m.reset_id != scene_reset || m.requester_session_id != scene_session) {
          Segment s;
          std::copy(std::begin(m.socket_pos), std::end(m.socket_pos), s.socket.pos.begin());
          std::copy(std::begin(m.socket_quat), std::end(m.socket_quat), s.socket.quat.begin());
          segments.push_back(std::move(s));
          have_scene = true;
          scene_reset = m.reset_id;
          scene_session = m.requester_session_id;
        }
      } else if (e.channel == "ROBOT_STATE") {
        const auto m = Decode<ddpgfd_msgs::robot_state_t>(e, path);
        ++summary.robot_states;
        // States before the first scene belong to no episode.
        if (have_scene && (segments.back().states.empty() || m.utime > segments.back().states.back().utime)) {
          segments.back().states.push_back(m);
        }
      } else {
        ++summary.other_events;
      }
    }
  }
  if (summary.robot_states == 0) throw StartupError("demos: " + path + " holds no ROBOT_STATE events (a log of the robot bus is needed)");
  if (summary.scene_states == 0) {
    throw StartupError("demos: " + path + " holds no SCENE_STATE events: where the socket was is unknown "
                       "(record the scene with the arm: the twin publishes it, on a real cell `ddpgfd scene`)");
  }

  const sim::InsertionTaskSpec& spec = sim::GetInsertionTask(task);
  sim::InsertionEnv env(spec);
  env.Reset(0);
  const auto period_us = static_cast<int64_t>(std::llround(sim::InsertionEnv::kControlPeriod * 1e6));
  core::DemoSet set;
  set.task = task;
  for (const Segment& segment : segments) {
    ++summary.segments;
    const auto& states = segment.states;
    auto moving = std::find_if(states.begin(), states.end(), [](const auto& s) { return Speed(s) > kMovingSpeed; });
    if (moving == states.end()) {
      ++summary.without_motion;
      continue;
    }
    // The state just before the motion began is the episode's start.
    size_t index = static_cast<size_t>(std::max<std::ptrdiff_t>(0, moving - states.begin() - 1));
    const int64_t t0 = states[index].utime;
    std::vector<size_t> samples{index};
    for (int k = 1; k <= sim::InsertionEnv::kMaxSteps; ++k) {
      const int64_t t = t0 + k * period_us;
      if (t > states.back().utime + period_us / 2) break;
      samples.push_back(Nearest(states, samples.back(), t));
    }
    if (samples.size() < 2) {
      ++summary.without_motion;
      continue;
    }
    std::vector<sim::ArmQ> reference;
    reference.reserve(samples.size());
    for (size_t i : samples) reference.push_back(Arm(states[i]).q);
    sim::TrajectoryFollower follower(reference, sim::InsertionEnv::kControlPeriod, sim::InsertionEnv::kActionScale);
    env.SetSocketPose(segment.socket);
    core::Episode episode;
    env.SetMeasuredArm(Arm(states[samples[0]]));
    std::vector<float> obs = env.Observe();
    for (size_t k = 0; k + 1 < samples.size(); ++k) {
      std::vector<float> action = follower.Act(obs);
      for (float a : action) summary.clipped_actions += std::abs(a) >= 1.0f ? 1 : 0;
      env.SetMeasuredArm(Arm(states[samples[k + 1]]));
      const auto rewards = env.ComputeRewards();
      std::vector<float> next = env.Observe();
      episode.steps.push_back({obs, action, static_cast<float>(rewards.sparse), static_cast<float>(rewards.shaped)});
      obs = std::move(next);
      if (rewards.success) {
        episode.terminated = true;
        break;
      }
    }
    if (!episode.terminated) {
      ++summary.without_success;
      continue;
    }
    episode.final_obs = obs;
    set.episodes.push_back(std::move(episode));
    ++summary.successes;
  }
  set.attempts = summary.segments;
  if (summary_out != nullptr) *summary_out = summary;
  if (set.episodes.empty()) {
    throw StartupError("demos: " + path + ": none of its " + std::to_string(summary.segments) +
                       " scene(s) holds a motion that reaches the goal (" + std::to_string(summary.without_motion) +
                       " without motion, " + std::to_string(summary.without_success) + " without success)");
  }
  return set;
}

}  // namespace ddpgfd::demos
