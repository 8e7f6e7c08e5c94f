#include "tools/robot/robot_demo.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "common/error.h"
#include "common/time.h"
#include "msgs/robot_bus_auth.h"
#include "msgs/robot_bus_endpoint.h"
#include "sim/insertion_demonstrator.h"
#include "sim/insertion_env.h"
#include "msgs/robot_bus_watch.h"

namespace ddpgfd::robot_tools {

using ddpgfd_msgs::agent_command_t;
using ddpgfd_msgs::safety_status_t;

DemoResult RunRobotDemo(bus::Bus& bus, const DemoOptions& o) {
  if (!(o.rate_hz > 0 && o.rate_hz <= 100)) throw StartupError("--rate-hz: use (0, 100]");
  const msgs::Key actor_key = msgs::RoleKey(o.key_file, "actor");
  msgs::RobotBusWatch watch(bus, msgs::LoadWatchKeys(o.key_file));
  const sim::InsertionTaskSpec& spec = sim::GetInsertionTask(o.task);
  sim::InsertionEnv env(spec);
  env.Reset(o.seed);
  sim::InsertionDemonstrator demonstrator(spec);
  demonstrator.Reset(o.seed);

  DemoResult result;
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(o.start_timeout_s * 1000));
  const auto gate = watch.WaitForStatus([](const safety_status_t&) { return true; }, timeout);
  if (!gate) {
    result.reason = "no SAFETY_STATUS from a gate";
    return result;
  }
  if (!watch.WaitForState(0, timeout)) {
    result.reason = "no ROBOT_STATE from a driver";
    return result;
  }
  auto publisher = bus.MakePublisher(bus::kAgentCommand);
  msgs::SignedSender<agent_command_t> sender(bus::kAgentCommand.name, actor_key, o.actor_id, NowUtime());
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / o.rate_hz));
  auto next = std::chrono::steady_clock::now();
  const auto started = next;
  for (; result.steps < o.max_steps; ++result.steps) {
    std::this_thread::sleep_until(next);
    next += period;
    const auto state = watch.state();
    const auto status = watch.status();
    if (status && status->session_id != gate->session_id) {
      // A new gate: this run was for the old one (a controller left from an
      // earlier session must not follow a restarted gate).
      result.reason = "the gate restarted";
      break;
    }
    if (status && status->state == safety_status_t::STATE_FAULT) {
      result.reason = "the gate faulted (fault " + std::to_string(status->fault_code) + ")";
      break;
    }
    // sim/'s observation of the measured arm, in the scene the driver
    // reports (SCENE_STATE), else the one --seed places.
    if (const auto scene = watch.scene()) {
      sim::InsertionEnv::SocketPose pose;
      std::copy(std::begin(scene->socket_pos), std::end(scene->socket_pos), pose.pos.begin());
      std::copy(std::begin(scene->socket_quat), std::end(scene->socket_quat), pose.quat.begin());
      env.SetSocketPose(pose);
    }
    sim::InsertionEnv::MeasuredArm arm;
    std::copy(std::begin(state->q), std::end(state->q), arm.q.begin());
    std::copy(std::begin(state->qd), std::end(state->qd), arm.qd.begin());
    std::copy(std::begin(state->tau), std::end(state->tau), arm.tau.begin());
    env.SetMeasuredArm(arm);
    const std::vector<float> obs = env.Observe();
    const auto rewards = env.ComputeRewards();
    result.goal_distance = rewards.goal_distance;
    if (rewards.success) {
      result.success = true;
      result.reason = "inserted";
      break;
    }
    const std::vector<float> action = demonstrator.Act(obs);
    agent_command_t c{};
    c.gate_session_id = gate->session_id;
    for (size_t j = 0; j < 7; ++j) {
      const float a = j < action.size() && std::isfinite(action[j]) ? std::clamp(action[j], -1.0f, 1.0f) : 0.0f;
      c.qd[j] = sim::InsertionEnv::kActionScale * a;
    }
    sender.Stamp(c, NowUtime());
    publisher.PublishBestEffort(c);
  }
  if (result.reason.empty()) result.reason = "max steps";
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  result.rate_hz = seconds > 0 ? result.steps / seconds : 0;
  spdlog::info("robot demo: {} after {} commands ({:.2f} Hz), goal distance {:.4f}", result.reason, result.steps,
               result.rate_hz, result.goal_distance);
  return result;
}

}  // namespace ddpgfd::robot_tools
