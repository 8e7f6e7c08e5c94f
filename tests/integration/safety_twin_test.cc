// The safety gate and the robot driver as processes against the MuJoCo twin
// (ddpgfd-safety, ddpgfd-driver, a robot actor), each case in its own
// network namespace. Timings are measured from the twin's own ROBOT_STATE
// stream (its measurement times) against the test's clock on the same host;
// the bounds are the issue's: actor killed -> decelerating within 302 ms and
// at rest within 500 ms; driver stopped -> gate FAULT within 11 ms; gate
// killed -> driver decelerating within 6 ms and at rest within 100 ms; 40 N
// on the twin -> FAULT_FORCE within 7 ms and at rest within 100 ms.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "common/bus/bus.h"
#include "common/mutex.h"
#include "common/process/child_process.h"
#include "common/time.h"
#include "tests/support/gate_faults.h"
#include "tests/support/host_stall_probe.h"
#include "tests/support/test_files.h"
#include "msgs/robot_bus_auth.h"
#include "msgs/robot_bus_endpoint.h"

namespace ddpgfd {
namespace {

using testing::IsTimingFault;
using testing::Slurp;
using testing::MaxSpeed;

namespace fs = std::filesystem;
using Args = std::vector<std::string>;
using ddpgfd_msgs::agent_command_t;
using ddpgfd_msgs::robot_state_t;
using ddpgfd_msgs::safety_control_t;
using ddpgfd_msgs::safety_status_t;

const std::string kBin = DDPGFD_BINARY_DIR;
constexpr int64_t kMs = 1000;  // us
constexpr int kWrist = 6;      // joint 7: turning it does not move the flange point
// The twin's wrist (armature 1 kg m^2, 9 N m, kv 40: sim/models/sawyer_common.xml)
// brakes at ~9 rad/s^2 with a 25 ms servo lag: from 0.25 rad/s it is at rest
// within ~90 ms of a hold.
constexpr double kWristSpeed = -0.25;

double Ms(int64_t us) { return static_cast<double>(us) / 1e3; }

class SafetyTwin : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ddpgfd-safety-" + std::to_string(getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ChildProcess keys({kBin + "/tools/ddpgfd", "safety", "keys", "--out", Path("robot.keys")});
    ASSERT_EQ(keys.Wait(10000), 0);
    safety_key_ = msgs::RoleKey(Path("robot.keys"), "safety");
    driver_key_ = msgs::RoleKey(Path("robot.keys"), "driver");
    actor_key_ = msgs::RoleKey(Path("robot.keys"), "actor");
    operator_key_ = msgs::RoleKey(Path("robot.keys"), "operator");
    bus_ = std::make_unique<bus::Bus>(bus::BusConfig{});
    subscriptions_.push_back(bus_->Subscribe<robot_state_t>(bus::kRobotState, [this](const robot_state_t& m) {
      if (!msgs::MessageMacMatches(m, bus::kRobotState.name, driver_key_)) return;
      MutexLock lock(mutex_);
      states_.push_back(m);
    }));
    subscriptions_.push_back(bus_->Subscribe<ddpgfd_msgs::robot_command_t>(
        bus::kRobotCommand, [this](const ddpgfd_msgs::robot_command_t& m) {
          MutexLock lock(mutex_);
          commands_.push_back(m);
        }));
    subscriptions_.push_back(bus_->Subscribe<safety_status_t>(bus::kSafetyStatus, [this](const safety_status_t& m) {
      if (!msgs::MessageMacMatches(m, bus::kSafetyStatus.name, safety_key_)) return;
      MutexLock lock(mutex_);
      statuses_.push_back(m);
    }));
  }
  void TearDown() override {
    for (auto& [name, p] : processes_) p->Signal(SIGCONT);
    processes_.clear();
    subscriptions_.clear();
    if (HasFailure()) {
      for (const char* name : {"driver", "safety", "agent"}) {
        std::printf("---- %s.log (tail)\n%s\n", name, Tail(Slurp(Path(std::string(name) + ".log"))).c_str());
      }
    }
    if (!HasFailure()) fs::remove_all(dir_);
    if (HasFailure()) probe_.Report();  // a HOST-STALL line makes the run void (rt_attempts)
  }
  static std::string Tail(const std::string& s) { return s.size() > 3000 ? s.substr(s.size() - 3000) : s; }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  ChildProcess& Start(const std::string& name, const Args& argv) {
    processes_[name] = std::make_unique<ChildProcess>(argv, Path(name + ".log"));
    return *processes_[name];
  }
  ChildProcess& StartDriver(const Args& extra = {}) {
    Args a{kBin + "/robot_driver/ddpgfd-driver", "--driver.key_file", Path("robot.keys"), "--twin.task", "peg",
           "--twin.seed", "3"};
    a.insert(a.end(), extra.begin(), extra.end());
    return Start("driver", a);
  }
  ChildProcess& StartGate(const Args& extra = {}) {
    Args a{kBin + "/safety/ddpgfd-safety", "--safety.key_file", Path("robot.keys"), "--safety.actor_ids", "1", "2"};
    a.insert(a.end(), extra.begin(), extra.end());
    return Start("safety", a);
  }
  ChildProcess& StartAgent(int joint, double velocity) {
    return Start("agent", {kBin + "/tools/ddpgfd", "robot-jog", "--key-file", Path("robot.keys"), "--joint",
                           std::to_string(joint), "--velocity", std::to_string(velocity), "--rate-hz", "6"});
  }

  std::optional<safety_status_t> WaitForStatus(const std::function<bool(const safety_status_t&)>& done,
                                               int64_t timeout_ms) {
    const int64_t end = MonotonicNs() + timeout_ms * 1'000'000;
    size_t seen = first_status_;
    while (MonotonicNs() < end) {
      {
        MutexLock lock(mutex_);
        for (; seen < statuses_.size(); ++seen) {
          if (done(statuses_[seen])) return statuses_[seen];
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return std::nullopt;
  }
  // Driver and gate up, the gate in HOLD on the driver's state (its latest
  // status). A timing fault meanwhile (nothing moves yet: a stall of this
  // host) is cleared as an operator would, with the operator's tool, and
  // said; the statuses before are not looked at again.
  bool WaitForHold(int64_t timeout_ms) {
    const int64_t end = MonotonicNs() + timeout_ms * 1'000'000;
    while (MonotonicNs() < end) {
      bool clear = false;
      {
        MutexLock lock(mutex_);
        if (!statuses_.empty()) {
          const safety_status_t& s = statuses_.back();
          if (s.state == +safety_status_t::STATE_HOLD && s.states_accepted > 200) {
            first_status_ = statuses_.size() - 1;
            return true;
          }
          clear = s.state == +safety_status_t::STATE_FAULT && IsTimingFault(s.fault_code) &&
                  NowUtime() - s.state_since_utime >= 1'000'000;  // the gate refuses younger faults
          if (clear) std::printf("before any motion: gate fault %d (timing), cleared as an operator would\n", s.fault_code);
        }
      }
      if (clear) {
        ChildProcess tool({kBin + "/tools/ddpgfd", "safety", "clear", "--key-file", Path("robot.keys")}, Path("operator.log"));
        (void)tool.Wait(15'000);
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    return false;
  }
  static std::string Describe(const std::optional<safety_status_t>& s) {
    if (!s) return "none";
    return "state " + std::to_string(s->state) + " fault " + std::to_string(s->fault_code) + " states accepted " +
           std::to_string(s->states_accepted);
  }
  std::optional<safety_status_t> LastStatus() {
    MutexLock lock(mutex_);
    if (statuses_.empty()) return std::nullopt;
    return statuses_.back();
  }
  std::vector<robot_state_t> StatesSince(int64_t utime) {
    MutexLock lock(mutex_);
    std::vector<robot_state_t> out;
    for (const auto& s : states_) {
      if (s.utime >= utime) out.push_back(s);
    }
    return out;
  }
  // Driver, gate and agent up, the wrist turning at kWristSpeed.
  void StartMoving() {
    StartDriver();
    StartGate();
    ASSERT_TRUE(WaitForHold(20000)) << "the gate never saw the driver's state; its last status: " << Describe(LastStatus());
    StartAgent(kWrist, kWristSpeed);
    ASSERT_TRUE(WaitForStatus([](const auto& s) { return s.state == +safety_status_t::STATE_OK; }, 10000));
    // At speed.
    const int64_t end = MonotonicNs() + 5'000'000'000;
    while (MonotonicNs() < end) {
      const auto recent = StatesSince(NowUtime() - 20 * kMs);
      if (!recent.empty() && std::abs(recent.back().qd[kWrist] - kWristSpeed) < 0.01) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    FAIL() << "the wrist never reached its commanded speed";
  }
  // From the states after `t0`: when the wrist first ran slower than its
  // fastest since t0 by 0.0005 rad/s (the twin is noise-free: the first
  // state of braking), and when the whole arm was first at rest (every joint
  // below 0.01 rad/s).
  struct Stop {
    int64_t decelerating_us = -1, rest_us = -1;
    double speed_before = 0;
  };
  Stop MeasureStop(int64_t t0) {
    Stop r;
    {
      MutexLock lock(mutex_);
      for (const auto& s : states_) {
        if (s.utime < t0) r.speed_before = std::abs(s.qd[kWrist]);
      }
    }
    double fastest = r.speed_before;
    for (const auto& s : StatesSince(t0)) {
      fastest = std::max(fastest, std::abs(s.qd[kWrist]));
      if (r.decelerating_us < 0 && std::abs(s.qd[kWrist]) < fastest - 0.0005) r.decelerating_us = s.utime - t0;
      if (r.rest_us < 0 && MaxSpeed(s.qd) < 0.01) r.rest_us = s.utime - t0;
    }
    return r;
  }

  // kill -9 `process` (the wrist turning), wait, and measure the stop from
  // the kill on.
  Stop KillAndMeasureStop(const std::string& process, int wait_ms) {
    const int64_t killed = NowUtime();
    processes_.at(process)->Signal(SIGKILL);
    std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
    const Stop stop = MeasureStop(killed);
    EXPECT_GT(stop.speed_before, 0.22) << "the wrist was not turning";
    EXPECT_GE(stop.decelerating_us, 0) << "never braked";
    std::printf("%s killed: decelerating after %.1f ms, at rest after %.1f ms\n", process.c_str(),
                Ms(stop.decelerating_us), Ms(stop.rest_us));
    return stop;
  }

  // The state stream around `t0`, for a failure's message.
  void PrintTrace(int64_t t0) {
    {
      MutexLock lock(mutex_);
      for (const auto& c : commands_) {
        if (c.utime >= t0 - 3 * kMs && c.utime < t0 + 150 * kMs && c.seq % 4 == 0) {
          std::printf("%+8.1f ms command mode %d wrist %+.4f\n", Ms(c.utime - t0), c.mode, c.qd[kWrist]);
        }
      }
    }
    for (const auto& s : StatesSince(t0 - 3 * kMs)) {
      if (s.utime > t0 + 150 * kMs) break;
      std::printf("%+8.1f ms mode %d wrist %+.4f max %.4f qd [%+.3f %+.3f %+.3f %+.3f %+.3f %+.3f %+.3f]\n", Ms(s.utime - t0),
                  s.mode, s.qd[kWrist], MaxSpeed(s.qd), s.qd[0], s.qd[1], s.qd[2], s.qd[3], s.qd[4], s.qd[5], s.qd[6]);
    }
  }

  fs::path dir_;
  msgs::Key safety_key_{}, driver_key_{}, actor_key_{}, operator_key_{};
  std::unique_ptr<bus::Bus> bus_;
  std::vector<bus::Subscription> subscriptions_;
  testing::HostStallProbe probe_;  // from the fixture's construction to its end
  std::map<std::string, std::unique_ptr<ChildProcess>> processes_;
  Mutex mutex_;
  std::vector<robot_state_t> states_ GUARDED_BY(mutex_);
  std::vector<safety_status_t> statuses_ GUARDED_BY(mutex_);
  size_t first_status_ = 0;  // WaitForStatus looks from here on (set by WaitForHold)
  std::vector<ddpgfd_msgs::robot_command_t> commands_ GUARDED_BY(mutex_);
};

TEST_F(SafetyTwin, ActorKilledTheArmDeceleratesWithin302msAndRestsWithin500ms) {
  ASSERT_NO_FATAL_FAILURE(StartMoving());
  const Stop stop = KillAndMeasureStop("agent", 800);
  ASSERT_GE(stop.rest_us, 0);
  EXPECT_LE(stop.decelerating_us, 302 * kMs);
  EXPECT_LE(stop.rest_us, 500 * kMs);
  const auto status = LastStatus();
  ASSERT_TRUE(status);
  EXPECT_EQ(status->state, +safety_status_t::STATE_AGENT_STALE);  // at rest, not a fault
}

TEST_F(SafetyTwin, DriverStoppedTheGateFaultsWithin11ms) {
  ASSERT_NO_FATAL_FAILURE(StartMoving());
  const int64_t stopped = NowUtime();
  processes_.at("driver")->Signal(SIGSTOP);
  const auto fault = WaitForStatus([](const auto& s) { return s.state == safety_status_t::STATE_FAULT; }, 2000);
  processes_.at("driver")->Signal(SIGCONT);
  ASSERT_TRUE(fault);
  EXPECT_EQ(fault->fault_code, 1);  // FAULT_STATE_STALE
  std::printf("driver stopped: gate FAULT after %.1f ms\n", Ms(fault->state_since_utime - stopped));
  EXPECT_LE(fault->state_since_utime - stopped, 11 * kMs);
}

TEST_F(SafetyTwin, GateKilledTheDriverDeceleratesWithin6msAndRestsWithin100ms) {
  ASSERT_NO_FATAL_FAILURE(StartMoving());
  const int64_t killed = NowUtime();
  const Stop stop = KillAndMeasureStop("safety", 300);
  ASSERT_GE(stop.rest_us, 0);
  EXPECT_LE(stop.decelerating_us, 6 * kMs);
  EXPECT_LE(stop.rest_us, 100 * kMs);
  if (HasFailure()) PrintTrace(killed);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto last = StatesSince(NowUtime() - 10 * kMs);
  ASSERT_FALSE(last.empty());
  EXPECT_EQ(last.back().mode, +robot_state_t::MODE_FAULT);  // no command for > 20 ms
}

TEST_F(SafetyTwin, GateStalledLikeABuildStallsItTurnsTheStallIntoAFault) {
  ASSERT_NO_FATAL_FAILURE(StartMoving());
  // A compile on this host stops even FIFO threads for ~100 ms
  // (../shared/facts/realtime.md); SIGSTOP does the same to the gate.
  const int64_t stalled = NowUtime();
  processes_.at("safety")->Signal(SIGSTOP);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  processes_.at("safety")->Signal(SIGCONT);
  const auto fault = WaitForStatus([](const auto& s) { return s.state == safety_status_t::STATE_FAULT; }, 2000);
  ASSERT_TRUE(fault);
  EXPECT_TRUE(fault->fault_code == 7 || fault->fault_code == 1) << fault->fault_code;  // loop stall or stale state
  // Meanwhile the driver held on its own watchdog: decelerating within 6 ms.
  const Stop stop = MeasureStop(stalled);
  ASSERT_GE(stop.decelerating_us, 0);
  EXPECT_LE(stop.decelerating_us, 6 * kMs);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto last = StatesSince(NowUtime() - 10 * kMs);
  ASSERT_FALSE(last.empty());
  EXPECT_LT(MaxSpeed(last.back().qd), 0.01);  // and stays at rest: no burst of stale output
}

TEST_F(SafetyTwin, A40NewtonPushFaultsWithin7msAndTheFaultClearsOnlyAsTheRulesSay) {
  // The twin pushes the plug with 40 N for 10 ms, 6 s after it starts (a
  // knock: a push held on would keep the velocity servos from rest).
  StartDriver({"--twin.push_at_s", "6", "--twin.push_force", "40", "0", "0", "--twin.push_duration_s", "0.01"});
  StartGate();
  ASSERT_TRUE(WaitForHold(20000)) << "the gate never saw the driver's state; its last status: " << Describe(LastStatus());
  StartAgent(kWrist, kWristSpeed);
  const auto fault = WaitForStatus([](const auto& s) { return s.state == safety_status_t::STATE_FAULT; }, 20000);
  ASSERT_TRUE(fault);
  EXPECT_EQ(fault->fault_code, 2);  // FAULT_FORCE
  int64_t push = -1;
  for (const auto& s : StatesSince(0)) {
    if (std::sqrt(s.f_ext[0] * s.f_ext[0] + s.f_ext[1] * s.f_ext[1] + s.f_ext[2] * s.f_ext[2]) > 20.0) {
      push = s.utime;
      break;
    }
  }
  ASSERT_GT(push, 0) << "the twin never reported the push";
  std::printf("|f_ext| from the push on (ms after it: N):");
  for (const auto& s : StatesSince(push)) {
    if (s.utime > push + 8 * kMs) break;
    std::printf(" %.1f: %.0f", Ms(s.utime - push), std::sqrt(s.f_ext[0] * s.f_ext[0] + s.f_ext[1] * s.f_ext[1] + s.f_ext[2] * s.f_ext[2]));
  }
  std::printf("\n");
  std::printf("40 N push: FAULT_FORCE after %.1f ms\n", Ms(fault->state_since_utime - push));
  EXPECT_LE(fault->state_since_utime - push, 7 * kMs);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const Stop stop = MeasureStop(push);
  ASSERT_GE(stop.rest_us, 0);
  EXPECT_LE(stop.rest_us, 100 * kMs);
  if (HasFailure()) PrintTrace(push);

  // The agent keeps sending; the fault stays. A clear signed with another
  // role's key is dropped; one too early (< 1 s) is refused.
  processes_.at("agent")->Signal(SIGKILL);
  auto publisher = bus_->MakePublisher(bus::kSafetyControl);
  auto send_clear = [&](const msgs::Key& key, msgs::SignedSender<safety_control_t>& sender) {
    safety_control_t c{};
    c.gate_session_id = fault->session_id;
    c.command = safety_control_t::COMMAND_CLEAR_FAULT;
    sender.Stamp(c, NowUtime());
    (void)key;
    ASSERT_TRUE(publisher.Publish(c).ok());
  };
  msgs::SignedSender<safety_control_t> forger(bus::kSafetyControl.name, actor_key_, 1, NowUtime());
  send_clear(actor_key_, forger);
  const auto forged = WaitForStatus([](const auto& s) { return s.rejected_mac >= 1; }, 2000);
  ASSERT_TRUE(forged);
  EXPECT_EQ(forged->state, +safety_status_t::STATE_FAULT);
  msgs::SignedSender<safety_control_t> operator_sender(bus::kSafetyControl.name, operator_key_, 1, NowUtime());
  send_clear(operator_key_, operator_sender);
  const auto early = WaitForStatus([](const auto& s) { return s.clears_refused >= 1; }, 2000);
  ASSERT_TRUE(early);
  EXPECT_EQ(early->state, +safety_status_t::STATE_FAULT);
  // After 1 s, at rest, the push over: the operator's tool clears it, to HOLD.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  ChildProcess clear({kBin + "/tools/ddpgfd", "safety", "clear", "--key-file", Path("robot.keys")}, Path("clear.log"));
  EXPECT_EQ(clear.Wait(10000), 0) << Slurp(Path("clear.log"));
  EXPECT_NE(Slurp(Path("clear.log")).find("cleared"), std::string::npos) << Slurp(Path("clear.log"));
  const auto held = WaitForStatus([](const auto& s) { return s.state == safety_status_t::STATE_HOLD; }, 2000);
  ASSERT_TRUE(held);
  EXPECT_EQ(held->fault_code, 0);
}

TEST_F(SafetyTwin, EarlyAndHostileCommandsAreDroppedAndCounted) {
  StartDriver();
  StartGate();
  // Early commands (the first 250 ms) for the gate's own session: refused.
  const auto first = WaitForStatus([](const auto&) { return true; }, 10000);
  ASSERT_TRUE(first);
  auto commands = bus_->MakePublisher(bus::kAgentCommand);
  msgs::SignedSender<agent_command_t> actor(bus::kAgentCommand.name, actor_key_, 2, NowUtime());
  auto command = [&](double qd) {
    agent_command_t c{};
    c.gate_session_id = first->session_id;
    c.qd[kWrist] = qd;
    return c;
  };
  for (int k = 0; k < 5; ++k) {
    agent_command_t c = command(0.3);
    actor.Stamp(c, NowUtime());
    ASSERT_TRUE(commands.Publish(c).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto early = WaitForStatus([](const auto& s) { return s.rejected_start_guard >= 1; }, 2000);
  ASSERT_TRUE(early) << "an early command was not refused";
  EXPECT_EQ(early->state, +safety_status_t::STATE_HOLD);
  ASSERT_TRUE(WaitForStatus([](const auto& s) { return s.states_accepted > 500; }, 10000));
  const safety_status_t before = *LastStatus();

  // Each kind of hostile message, a known number of times. AGENT_COMMAND's
  // LCM queue holds one message (the newest command wins), so a burst could
  // lose some before the gate sees them: each is given 10 ms to be handled.
  auto send = [&](agent_command_t c) {
    ASSERT_TRUE(commands.Publish(c).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  };
  agent_command_t forged = command(0.3);
  msgs::SignedSender<agent_command_t> wrong_key(bus::kAgentCommand.name, driver_key_, 2, NowUtime());
  wrong_key.Stamp(forged, NowUtime());
  send(forged);  // 1 mac
  agent_command_t tampered = command(0.3);
  actor.Stamp(tampered, NowUtime());
  tampered.qd[kWrist] = 3.0;  // changed after signing
  send(tampered);  // 2 mac
  agent_command_t good = command(0.0);
  actor.Stamp(good, NowUtime());
  send(good);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  send(good);  // 1 replay
  agent_command_t skewed = command(0.3);
  actor.Stamp(skewed, NowUtime() - 200 * kMs);
  send(skewed);  // 1 clock skew
  agent_command_t nan = command(std::nan(""));
  actor.Stamp(nan, NowUtime());
  send(nan);  // 1 nan
  msgs::SignedSender<agent_command_t> stranger(bus::kAgentCommand.name, actor_key_, 99, NowUtime());
  agent_command_t unknown = command(0.3);
  stranger.Stamp(unknown, NowUtime());
  send(unknown);  // 1 source
  // An older session of actor 2 (its timestamps before the current one's newest).
  msgs::SignedSender<agent_command_t> old_session(bus::kAgentCommand.name, actor_key_, 2, NowUtime() - 1'000'000);
  agent_command_t old = command(0.3);
  old_session.Stamp(old, NowUtime() - 50 * kMs);
  send(old);  // 1 old session
  agent_command_t other_gate = command(0.3);
  other_gate.gate_session_id = first->session_id - 1;
  actor.Stamp(other_gate, NowUtime());
  send(other_gate);  // 1 start guard (another gate's session)
  // Bytes that are no agent_command_t, and one too large for the channel.
  auto raw = bus_->CreateRawWriter(bus_->channels().Get(bus::kAgentCommand.name));
  ASSERT_TRUE(raw->Write(std::vector<uint8_t>(40, 0xab)).ok());                  // 1 malformed
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  (void)raw->Write(std::vector<uint8_t>(70000, 0x00));                           // 1 oversized (or refused here)

  const auto after = WaitForStatus(
      [&](const auto& s) {
        return s.rejected_mac >= before.rejected_mac + 2 && s.rejected_replay >= before.rejected_replay + 1 &&
               s.rejected_clock_skew >= before.rejected_clock_skew + 1 && s.rejected_nan >= before.rejected_nan + 1 &&
               s.rejected_source >= before.rejected_source + 1 &&
               s.rejected_old_session >= before.rejected_old_session + 1 &&
               s.rejected_start_guard >= before.rejected_start_guard + 1 &&
               s.rejected_malformed >= before.rejected_malformed + 1;
      },
      3000);
  if (!after) {
    const safety_status_t now = *LastStatus();
    std::printf("counted after 3 s: mac %lld replay %lld skew %lld nan %lld source %lld old session %lld start guard "
                "%lld malformed %lld; gate state %d fault %d\n",
                static_cast<long long>(now.rejected_mac - before.rejected_mac),
                static_cast<long long>(now.rejected_replay - before.rejected_replay),
                static_cast<long long>(now.rejected_clock_skew - before.rejected_clock_skew),
                static_cast<long long>(now.rejected_nan - before.rejected_nan),
                static_cast<long long>(now.rejected_source - before.rejected_source),
                static_cast<long long>(now.rejected_old_session - before.rejected_old_session),
                static_cast<long long>(now.rejected_start_guard - before.rejected_start_guard),
                static_cast<long long>(now.rejected_malformed - before.rejected_malformed), now.state, now.fault_code);
  }
  ASSERT_TRUE(after) << "not every hostile message was counted";
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const safety_status_t s = *LastStatus();
  EXPECT_EQ(s.rejected_mac - before.rejected_mac, 2);
  EXPECT_EQ(s.rejected_replay - before.rejected_replay, 1);
  EXPECT_EQ(s.rejected_clock_skew - before.rejected_clock_skew, 1);
  EXPECT_EQ(s.rejected_nan - before.rejected_nan, 1);
  EXPECT_EQ(s.rejected_source - before.rejected_source, 1);
  EXPECT_EQ(s.rejected_old_session - before.rejected_old_session, 1);
  EXPECT_EQ(s.rejected_start_guard - before.rejected_start_guard, 1);
  EXPECT_GE(s.rejected_malformed - before.rejected_malformed, 1);
  // None of it faulted, stalled or moved the arm; the one good command (0 rad/s) was taken.
  EXPECT_NE(s.state, +safety_status_t::STATE_FAULT);
  EXPECT_GT(s.ticks, before.ticks + 250);
  EXPECT_EQ(s.commands_accepted - before.commands_accepted, 1);
  // Actor 2's session skipped 3 seq numbers between commands the gate took:
  // the tampered one before `good` and the skewed and NaN ones before
  // `other_gate` (worked out from the order above).
  EXPECT_EQ(s.commands_missed - before.commands_missed, 3);
  for (const auto& st : StatesSince(NowUtime() - 200 * kMs)) EXPECT_LT(MaxSpeed(st.qd), 0.01);
  EXPECT_FALSE(processes_.at("safety")->Wait(0).has_value());  // still running
}

TEST_F(SafetyTwin, TheScriptedDemonstratorInsertsThePegThroughTheGate) {
  StartDriver();
  // Contact is the task: the insertion profile of the force limits (the
  // defaults fault at the socket's rim, measured below).
  StartGate({"--config", std::string(DDPGFD_SOURCE_DIR) + "/deploy/config/safety-contact.toml"});
  ASSERT_TRUE(WaitForStatus([](const auto& s) { return s.states_accepted > 500; }, 20000));
  ChildProcess demo({kBin + "/tools/ddpgfd", "robot-demo", "--key-file", Path("robot.keys"), "--task", "peg", "--seed",
                     "3", "--rate-hz", "6"},
                    Path("demo.log"));
  EXPECT_EQ(demo.Wait(60000), 0) << Tail(Slurp(Path("demo.log")));
  const std::string log = Slurp(Path("demo.log"));
  EXPECT_NE(log.find("robot demo: success"), std::string::npos) << Tail(log);
  const auto status = LastStatus();
  ASSERT_TRUE(status);
  EXPECT_NE(status->state, +safety_status_t::STATE_FAULT) << status->fault_code;
  // The contact the insertion makes, as the twin reports it.
  double force = 0;
  std::array<double, 7> torque{};
  for (const auto& s : StatesSince(0)) {
    force = std::max(force, std::sqrt(s.f_ext[0] * s.f_ext[0] + s.f_ext[1] * s.f_ext[1] + s.f_ext[2] * s.f_ext[2]));
    for (size_t j = 0; j < 7; ++j) torque[j] = std::max(torque[j], std::abs(s.tau_ext[j]));
  }
  std::printf("insertion contact: |f_ext| up to %.1f N, |tau_ext| up to [%.1f %.1f %.1f %.1f %.1f %.1f %.1f] N m\n", force,
              torque[0], torque[1], torque[2], torque[3], torque[4], torque[5], torque[6]);
  std::printf("%s", log.substr(log.rfind("robot demo:")).c_str());
}

}  // namespace
}  // namespace ddpgfd
