// The robot path as processes, each case in its own network namespace:
// ddpgfd-driver (the MuJoCo twin) + ddpgfd-safety (the contact limits of
// deploy/config/safety-contact.toml) + `ddpgfd-actor --env robot`, acting
// with a policy trained in simulation (tests/data/peg_sim_policy.nn: the
// quickstart's settings at 60,000 env steps, 94% in simulation). Checked from
// the bus: the actor's episode reports, the gate's SAFETY_STATUS and every
// ROBOT_STATE of the twin against the arm model's joint ranges.
//
// This kernel has no PREEMPT_RT: now and then a FIFO loop stalls past its
// bound and the gate latches a timing fault, as it must (FAULT_STATE_STALE,
// FAULT_DRIVER_FAULT after the driver's command timeout, FAULT_LOOP_STALL).
// The fixture plays the operator for those only: `ddpgfd safety clear` once
// the gate accepts it, and the cases check what the robot path does about
// them (the episode in flight is aborted, never sent). Any other fault fails.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <csignal>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include "common/bus/bus.h"
#include "common/mutex.h"
#include "common/process/child_process.h"
#include "common/time.h"
#include "tests/support/gate_faults.h"
#include "tests/support/host_stall_probe.h"
#include "tests/support/test_files.h"
#include "msgs/robot_bus_auth.h"
#include "msgs/robot_bus_endpoint.h"
#include "sim/insertion_env.h"

namespace ddpgfd {
namespace {

using testing::IsTimingFault;
using testing::Slurp;
using testing::MaxSpeed;

namespace fs = std::filesystem;
using Args = std::vector<std::string>;
using ddpgfd_msgs::episode_report_t;
using ddpgfd_msgs::robot_state_t;
using ddpgfd_msgs::safety_status_t;

// The build and source trees (from CMake); functions, not globals, so that
// nothing that allocates runs before main.
std::string Bin() { return DDPGFD_BINARY_DIR; }
std::string Source() { return DDPGFD_SOURCE_DIR; }
constexpr int kActorId = 1;

class RobotPath : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ddpgfd-robotpath-" + std::to_string(getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ChildProcess keys({Bin() + "/tools/ddpgfd", "safety", "keys", "--out", Path("robot.keys")});
    ASSERT_EQ(keys.Wait(10000), 0);
    safety_key_ = msgs::RoleKey(Path("robot.keys"), "safety");
    driver_key_ = msgs::RoleKey(Path("robot.keys"), "driver");
    // The arm's joint ranges, from the model the twin runs.
    sim::InsertionEnv env(sim::GetInsertionTask("peg"));
    for (size_t j = 0; j < 7; ++j) {
      lower_[j] = env.model()->jnt_range[2 * j];
      upper_[j] = env.model()->jnt_range[2 * j + 1];
    }
    bus_ = std::make_unique<bus::Bus>(bus::BusConfig{});
    subscriptions_.push_back(bus_->Subscribe<robot_state_t>(bus::kRobotState, [this](const robot_state_t& m) {
      if (!msgs::MessageMacMatches(m, bus::kRobotState.name, driver_key_)) return;
      MutexLock lock(mutex_);
      ++states_;
      last_state_ns_ = MonotonicNs();
      for (size_t j = 0; j < 7; ++j) {
        if (m.q[j] < lower_[j] || m.q[j] > upper_[j]) ++out_of_range_;
      }
      last_state_ = m;
    }));
    subscriptions_.push_back(bus_->Subscribe<safety_status_t>(bus::kSafetyStatus, [this](const safety_status_t& m) {
      if (!msgs::MessageMacMatches(m, bus::kSafetyStatus.name, safety_key_)) return;
      MutexLock lock(mutex_);
      if (m.state == safety_status_t::STATE_FAULT) faults_.insert({m.session_id, m.state_since_utime, m.fault_code});
      last_status_ = m;
      last_status_ns_ = MonotonicNs();
    }));
    subscriptions_.push_back(bus_->Subscribe<episode_report_t>(bus::kEpisodeReport, [this](const episode_report_t& r) {
      MutexLock lock(mutex_);
      reports_.push_back(r);
    }));
    subscriptions_.push_back(bus_->Subscribe<ddpgfd_msgs::replay_stats_t>(bus::kReplayStats, [this](const auto& r) {
      MutexLock lock(mutex_);
      replay_stats_ = r;
    }));
    subscriptions_.push_back(bus_->Subscribe<ddpgfd_msgs::learner_stats_t>(bus::kLearnerStats, [this](const auto&) {
      MutexLock lock(mutex_);
      last_learner_stats_ns_ = MonotonicNs();
    }));
    subscriptions_.push_back(bus_->Subscribe<ddpgfd_msgs::actor_stats_t>(bus::kActorStats, [this](const auto& a) {
      MutexLock lock(mutex_);
      if (a.actor_id == kActorId) actor_stats_ = a;
    }));
    operator_ = std::thread([this] { ClearTimingFaults(); });
  }
  void TearDown() override {
    stop_operator_ = true;
    operator_.join();
    {
      MutexLock lock(mutex_);
      for (const auto& f : faults_) std::printf("gate fault %d (session %lld)\n", f.code, static_cast<long long>(f.session));
      std::printf("timing faults cleared by the test's operator: %d\n", operator_clears_);
    }
    processes_.clear();
    subscriptions_.clear();
    if (HasFailure()) {
      for (const char* name : {"driver", "safety", "actor"}) {
        const std::string log = Slurp(Path(std::string(name) + ".log"));
        std::printf("---- %s.log (tail)\n%s\n", name, log.size() > 3000 ? log.substr(log.size() - 3000).c_str() : log.c_str());
      }
    }
    if (!HasFailure()) fs::remove_all(dir_);
    if (HasFailure()) probe_.Report();  // a HOST-STALL line makes the run void (rt_attempts)
  }
  [[nodiscard]] std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  ChildProcess& Start(const std::string& name, const Args& argv) {
    processes_[name] = std::make_unique<ChildProcess>(argv, Path(name + ".log"));
    return *processes_[name];
  }
  void StartRobotStack() {
    Start("driver", {Bin() + "/robot_driver/ddpgfd-driver", "--driver.key_file", Path("robot.keys"), "--twin.task", "peg",
                     "--twin.seed", "3"});
    Start("safety", {Bin() + "/safety/ddpgfd-safety", "--config", Source() + "/deploy/config/safety-contact.toml",
                     "--safety.key_file", Path("robot.keys"), "--safety.actor_ids", std::to_string(kActorId)});
  }
  ChildProcess& StartRobotActor(const Args& extra) {
    Args a{Bin() + "/actor/ddpgfd-actor", "--env", "robot", "--task", "peg", "--actor_id", std::to_string(kActorId),
           "--robot.key_file", Path("robot.keys"), "--policy", Source() + "/tests/data/peg_sim_policy.nn"};
    a.insert(a.end(), extra.begin(), extra.end());
    return Start("actor", a);
  }
  bool WaitFor(const std::function<bool()>& done, int64_t timeout_ms) {
    const int64_t end = MonotonicNs() + timeout_ms * 1'000'000;
    while (MonotonicNs() < end) {
      {
        MutexLock lock(mutex_);
        if (done()) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    MutexLock lock(mutex_);
    return done();
  }
  size_t Reports() {
    MutexLock lock(mutex_);
    return reports_.size();
  }
  // The operator: a timing fault is cleared with the operator's tool, as on
  // the cell; the gate itself decides whether a clear is allowed yet (the
  // fault at least 1 s old, the arm at rest), so a refused one is retried.
  void ClearTimingFaults() {
    while (!stop_operator_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      bool clear = false;
      {
        MutexLock lock(mutex_);
        clear = last_status_ && last_status_->state == safety_status_t::STATE_FAULT &&
                IsTimingFault(last_status_->fault_code) && NowUtime() - last_status_->state_since_utime > 1'000'000;
      }
      if (!clear) continue;
      ChildProcess tool({Bin() + "/tools/ddpgfd", "safety", "clear", "--key-file", Path("robot.keys")}, Path("operator.log"));
      if (tool.Wait(15'000) == 0) {
        MutexLock lock(mutex_);
        ++operator_clears_;
      }
    }
  }
  struct Fault {
    int64_t session, since;
    int32_t code;
    bool operator<(const Fault& o) const { return std::tie(session, since, code) < std::tie(o.session, o.since, o.code); }
  };
  int TimingFaults() REQUIRES(mutex_) {
    return static_cast<int>(std::count_if(faults_.begin(), faults_.end(), [](const Fault& f) { return IsTimingFault(f.code); }));
  }
  int OtherFaults() REQUIRES(mutex_) { return static_cast<int>(faults_.size()) - TimingFaults(); }

  fs::path dir_;
  msgs::Key safety_key_{}, driver_key_{};
  std::array<double, 7> lower_{}, upper_{};
  std::unique_ptr<bus::Bus> bus_;
  std::map<std::string, std::unique_ptr<ChildProcess>> processes_;
  Mutex mutex_;
  int64_t states_ GUARDED_BY(mutex_) = 0;
  int64_t out_of_range_ GUARDED_BY(mutex_) = 0;
  std::set<Fault> faults_ GUARDED_BY(mutex_);  // each latched fault once
  int operator_clears_ GUARDED_BY(mutex_) = 0;
  std::optional<robot_state_t> last_state_ GUARDED_BY(mutex_);
  std::optional<safety_status_t> last_status_ GUARDED_BY(mutex_);
  // When the newest ROBOT_STATE, SAFETY_STATUS and LEARNER_STATS arrived
  // (MonotonicNs): which process outlived which.
  int64_t last_state_ns_ GUARDED_BY(mutex_) = 0, last_status_ns_ GUARDED_BY(mutex_) = 0,
          last_learner_stats_ns_ GUARDED_BY(mutex_) = 0;
  std::vector<episode_report_t> reports_ GUARDED_BY(mutex_);
  std::optional<ddpgfd_msgs::replay_stats_t> replay_stats_ GUARDED_BY(mutex_);
  std::optional<ddpgfd_msgs::actor_stats_t> actor_stats_ GUARDED_BY(mutex_);
  std::vector<bus::Subscription> subscriptions_;
  testing::HostStallProbe probe_;  // from the fixture's construction to its end
  std::atomic<bool> stop_operator_{false};
  std::thread operator_;
};

TEST_F(RobotPath, SimTrainedPolicyInsertsThroughGateAndTwin) {
  // The acceptance's >= 90% of 20 episodes, reduced to 6 episodes (>= 5) for the suite.
  StartRobotStack();
  ChildProcess& actor = StartRobotActor({"--eval", "true", "--max_episodes", "6"});
  const auto status = actor.Wait(150'000);
  ASSERT_TRUE(status.has_value()) << "the robot actor did not finish 6 episodes in 150 s";
  EXPECT_EQ(*status, 0);
  const std::string log = Slurp(Path("actor.log"));
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex(R"((\d+) episodes \((\d+) successes\), (\d+) aborted)"))) << log;
  EXPECT_EQ(std::stoi(m[1]), 6);
  EXPECT_GE(std::stoi(m[2]), 5);
  MutexLock lock(mutex_);
  // An episode is aborted only by a fault (or a gate restart) in flight.
  EXPECT_LE(std::stoi(m[3]), TimingFaults());
  EXPECT_EQ(reports_.size(), 6u);
  int successes = 0;
  for (const auto& r : reports_) {
    EXPECT_EQ(r.actor_id, kActorId);
    EXPECT_TRUE(r.is_eval);
    EXPECT_EQ(r.task, "peg");
    successes += r.success ? 1 : 0;
  }
  EXPECT_EQ(successes, std::stoi(m[2]));  // the bus saw what the actor counted
  EXPECT_EQ(OtherFaults(), 0) << "the gate faulted for another cause than a stall";
  EXPECT_GT(states_, 20'000);  // the twin's 1 kHz stream for the whole run
  EXPECT_EQ(out_of_range_, 0) << "a joint left its range";
}

TEST_F(RobotPath, RobotActorKilledTheArmRestsAndARestartResumes) {
  StartRobotStack();
  StartRobotActor({"--eval", "true"});
  ASSERT_TRUE(WaitFor([&]() REQUIRES(mutex_) { return reports_.size() >= 1; }, 60'000)) << "no episode in 60 s";
  // Mid-motion (an episode or a reset under way): kill -9.
  ASSERT_TRUE(WaitFor([&]() REQUIRES(mutex_) { return last_state_ && MaxSpeed(last_state_->qd) > 0.05; }, 20'000)) << "the arm never moved";
  processes_.at("actor")->Signal(SIGKILL);
  ASSERT_TRUE(processes_.at("actor")->Wait(5000).has_value());
  const int64_t killed = MonotonicNs();
  // The gate's agent watchdog (300 ms) takes over and brings the arm to rest.
  EXPECT_TRUE(WaitFor([&]() REQUIRES(mutex_) { return last_status_ && last_status_->state == safety_status_t::STATE_AGENT_STALE; }, 1000))
      << "the gate did not notice the silent agent";
  EXPECT_TRUE(WaitFor([&]() REQUIRES(mutex_) { return last_state_ && MaxSpeed(last_state_->qd) < 0.02; }, 2000)) << "the arm is not at rest";
  const double rest_s = static_cast<double>(MonotonicNs() - killed) * 1e-9;
  EXPECT_LT(rest_s, 2.0);
  // At rest it stays at rest while no one commands it.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  {
    MutexLock lock(mutex_);
    EXPECT_LT(MaxSpeed(last_state_->qd), 0.02);
  }
  // A restarted actor (a new session, the same id) resumes: its episodes arrive, no fault.
  const size_t before = Reports();
  StartRobotActor({"--eval", "true"});
  EXPECT_TRUE(WaitFor([&]() REQUIRES(mutex_) { return reports_.size() >= before + 2; }, 60'000)) << "the restarted actor did not resume";
  MutexLock lock(mutex_);
  EXPECT_EQ(OtherFaults(), 0) << "the gate faulted for another cause than a stall";
  EXPECT_EQ(out_of_range_, 0);
}

TEST_F(RobotPath, LearnerAndReplayKilledTheRobotActsOnAndEveryTransitionArrivesOnce) {
  ChildProcess normalizer({Bin() + "/tools/ddpgfd", "normalizer", "--task", "peg", "--out", Path("normalizer.nn")});
  ASSERT_EQ(normalizer.Wait(120'000), 0);
  StartRobotStack();
  const Args replay{Bin() + "/replay_server/ddpgfd-replay", "--obs_dim", "35", "--act_dim", "7", "--n_step", "10",
                    "--gamma", "0.97", "--rate_limiter.replay_ratio", "40", "--rate_limiter.min_size", "64",
                    "--data_dir", Path("replay")};
  const Args learner{Bin() + "/learner/ddpgfd-learner", "--normalizer", Path("normalizer.nn"), "--publish_every", "50",
                     "--checkpoint_dir", Path("checkpoints")};
  Start("replay", replay);
  Start("learner", learner);
  // A training robot actor (noise, never waiting), starting from the sim policy.
  StartRobotActor({"--n_step", "10", "--gamma", "0.97"});
  // It trains: the learner's weights reach it (a version >= 0 on its episodes).
  ASSERT_TRUE(WaitFor([&]() REQUIRES(mutex_) { return !reports_.empty() && reports_.back().policy_version >= 0; }, 120'000))
      << "no episode acted with the learner's weights";
  // kill -9 the learner: the robot acts on with its last weights.
  processes_.at("learner")->Signal(SIGKILL);
  ASSERT_TRUE(processes_.at("learner")->Wait(5000).has_value());
  size_t at_kill = Reports();
  int64_t version = 0;
  {
    MutexLock lock(mutex_);
    version = reports_.back().policy_version;
  }
  ASSERT_TRUE(WaitFor([&]() REQUIRES(mutex_) { return reports_.size() >= at_kill + 2; }, 60'000)) << "the actor stopped with the learner";
  {
    MutexLock lock(mutex_);
    for (size_t i = at_kill + 1; i < reports_.size(); ++i) EXPECT_GE(reports_[i].policy_version, version);
  }
  // kill -9 the replay server: the robot acts on, its batches wait unacknowledged.
  processes_.at("replay")->Signal(SIGKILL);
  ASSERT_TRUE(processes_.at("replay")->Wait(5000).has_value());
  at_kill = Reports();
  ASSERT_TRUE(WaitFor([&]() REQUIRES(mutex_) { return reports_.size() >= at_kill + 2; }, 60'000)) << "the actor stopped with the replay server";
  // The replay server restarts on its data directory: what the actor sent while it was down arrives.
  {
    MutexLock lock(mutex_);
    replay_stats_.reset();
  }
  Start("replay", replay);
  Start("learner", learner);
  ASSERT_TRUE(WaitFor([&]() REQUIRES(mutex_) { return replay_stats_.has_value(); }, 30'000));
  // Stop the actor; its last ACTOR_STATS counts what it sent (and, stopping, it waits for the acks).
  processes_.at("actor")->Signal(SIGTERM);
  ASSERT_TRUE(processes_.at("actor")->Wait(30'000).has_value());
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));  // one more REPLAY_STATS
  MutexLock lock(mutex_);
  ASSERT_TRUE(actor_stats_.has_value());
  ASSERT_TRUE(replay_stats_.has_value());
  EXPECT_GT(actor_stats_->transitions_sent, 0);
  // Every transition the robot produced is held once: none lost, none twice.
  EXPECT_EQ(replay_stats_->size, actor_stats_->transitions_sent);
  EXPECT_EQ(OtherFaults(), 0) << "the gate faulted for another cause than a stall";
  EXPECT_EQ(out_of_range_, 0) << "a joint left its range";
  // The batches of the outage reached the new server because the actor resent them.
  EXPECT_NE(Slurp(Path("actor.log")).find("resending"), std::string::npos);
}

// `ddpgfd train --robot` itself, the launcher users run (README, bench/run
// robot-learning): the twin, the gate, a robot actor starting from the sim
// policy, the replay server and the learner, for one robot minute. Checked
// from the bus against what the launcher wrote: its episode counts, its
// robot curve, its fault count, and that it stopped the learning stack
// first, then the gate, then the driver, with the arm at rest.
TEST_F(RobotPath, TrainRobotRunsTheStackForItsMinutesAndStopsTheGateThenTheDriverLast) {
  const std::string out = Path("run");
  ChildProcess train({Bin() + "/tools/ddpgfd", "train", "--robot", "--task", "peg", "--no-demos", "--policy",
                      Source() + "/tests/data/peg_sim_policy.nn", "--key-file", Path("robot.keys"), "--auto-clear",
                      "--robot-minutes", "1", "--env-steps", "100000", "--final-eval-episodes", "5", "--log-level",
                      "warn", "--out", out},
                     Path("train.log"));
  const auto status = train.Wait(300'000);
  ASSERT_TRUE(status.has_value()) << "ddpgfd train --robot --robot-minutes 1 still running after 300 s";
  ASSERT_EQ(*status, 0) << Slurp(Path("train.log"));
  const int64_t stopped = MonotonicNs();
  std::ifstream in(out + "/summary.json");
  const auto summary = nlohmann::json::parse(in);
  const auto& robot = summary.at("robot");
  EXPECT_EQ(robot.at("driver_backend"), "mujoco_twin");
  EXPECT_EQ(robot.at("actors"), 1);
  // It stopped at the robot minute, not at --env-steps: a minute at the
  // agent's 6 Hz is at most 360 steps (fewer: resets take time too), and
  // the whole run (the minute, the start before it, the stop and a 5-episode
  // sim evaluation after it) is well under 3 minutes.
  const auto robot_steps = robot.at("env_steps").get<int64_t>();
  EXPECT_GT(robot_steps, 30);
  EXPECT_LE(robot_steps, 361);
  EXPECT_GE(robot.at("minutes").get<double>(), 1.0);
  EXPECT_LT(robot.at("minutes").get<double>(), 3.0);
  MutexLock lock(mutex_);
  // The launcher's episode counts are the robot actor's (id 500), as its
  // reports on the bus show them, and its curve is the noise-free ones, in order.
  std::vector<episode_report_t> robot_reports;
  for (const auto& r : reports_) {
    if (r.actor_id == 500) robot_reports.push_back(r);
  }
  ASSERT_FALSE(robot_reports.empty()) << "no robot episode";
  EXPECT_EQ(robot.at("episodes").get<size_t>(), robot_reports.size());
  std::vector<int> eval_success;
  int64_t successes = 0;
  for (const auto& r : robot_reports) {
    successes += r.success ? 1 : 0;
    if (r.is_eval) eval_success.push_back(r.success ? 1 : 0);
  }
  EXPECT_EQ(robot.at("successes").get<int64_t>(), successes);
  EXPECT_EQ(robot.at("eval_episodes").get<size_t>(), eval_success.size());
  std::ifstream curve(out + "/robot_curve.csv");
  std::string line;
  ASSERT_TRUE(std::getline(curve, line));
  EXPECT_EQ(line, "robot_minutes,success,success_last_10");
  std::vector<int> curve_success;
  double previous_minutes = -1;
  while (std::getline(curve, line)) {
    const double minutes = std::stod(line.substr(0, line.find(',')));
    EXPECT_GE(minutes, previous_minutes);
    EXPECT_LE(minutes, 1.5);
    previous_minutes = minutes;
    curve_success.push_back(std::stoi(line.substr(line.find(',') + 1)));
  }
  EXPECT_EQ(curve_success, eval_success);
  // The robot learned while it acted: the learner's weights reached it.
  EXPECT_TRUE(std::any_of(robot_reports.begin(), robot_reports.end(),
                          [](const episode_report_t& r) { return r.policy_version >= 0; }))
      << "every robot episode acted with the start policy";
  // Every fault the gate latched is in the launcher's count.
  EXPECT_EQ(robot.at("gate_faults").get<size_t>(), faults_.size());
  // Stop order: the gate outlived the learning stack, the driver the gate,
  // and the last state the driver sent is an arm at rest.
  ASSERT_TRUE(last_state_ && last_learner_stats_ns_ > 0 && last_status_ns_ > 0);
  EXPECT_GT(last_status_ns_, last_learner_stats_ns_) << "the gate stopped before the learner";
  EXPECT_GT(last_state_ns_, last_status_ns_) << "the driver stopped before the gate";
  EXPECT_LT(MaxSpeed(last_state_->qd), 0.02) << "the arm was moving when the driver stopped";
  EXPECT_LT(last_state_ns_, stopped);
  EXPECT_EQ(out_of_range_, 0) << "a joint left its range";
}

}  // namespace
}  // namespace ddpgfd
