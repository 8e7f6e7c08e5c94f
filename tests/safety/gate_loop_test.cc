// The gate's loop body (safety/gate_loop.h) against a simulated arm that
// follows the commanded velocity exactly, in simulated time: the watchdog
// timings of the issue seen on the output, the held output in a state gap,
// the restart from the measured motion, and no jump after a cleared fault.
#include <gtest/gtest.h>

#include <cmath>

#include "safety/gate_loop.h"
#include "safety/kinematics.h"

namespace ddpgfd::safety {
namespace {

constexpr int64_t kMs = 1000;
const JointArray kHome{0, -1.18, 0, 2.18, 0, 0.57, 3.3161};  // the peg task's home pose

class ArmRig {
 public:
  ArmRig() : loop_(config_) { q_ = kHome; }

  // One 1 ms tick: the arm's state (unless `state_gap`), the loop, the arm
  // moving with the output (unless the driver holds).
  void Tick(bool state_gap = false) {
    now_ += kMs;
    if (!state_gap) {
      StateMail m;
      m.state.valid = true;
      m.state.received_us = now_;
      m.state.seq = ++seq_;
      m.state.mode = driver_mode_;
      m.state.q = q_;
      m.state.qd = qd_;
      loop_.state_mailbox().Publish(m);
    }
    loop_.Tick(now_);
    ASSERT_TRUE(loop_.output().TakeNewest(&out_));
    // A driver that does as the gate asks (when follow_mode_), and an arm
    // whose servo lags by lag_s_ (0: it follows at once).
    if (follow_mode_) driver_mode_ = out_.mode == DriverMode::kHold ? DriverMode::kHold : DriverMode::kVelocity;
    if (lag_s_ > 0) {
      const JointArray target = driver_mode_ == DriverMode::kVelocity ? out_.qd : JointArray{};
      for (size_t j = 0; j < kJoints; ++j) qd_[j] += (target[j] - qd_[j]) * (0.001 / lag_s_);
    } else if (driver_mode_ == DriverMode::kVelocity) {
      qd_ = out_.qd;
    }
    for (size_t j = 0; j < kJoints; ++j) q_[j] += qd_[j] * 0.001;
  }
  void Command(const JointArray& qd) {
    CommandMail m;
    m.command.valid = true;
    m.command.received_us = now_;
    m.command.age_at_receipt_us = 1 * kMs;
    m.command.serial = ++serial_;
    m.command.qd = qd;
    loop_.command_mailbox().Publish(m);
  }
  void Clear() { loop_.clear_mailbox().Publish(ClearMail{++clears_}); }
  // Ticks for `ms`, with a command every 167 ms (6 Hz) when `agent`.
  void Run(int64_t ms, const JointArray* agent = nullptr) {
    for (int64_t k = 0; k < ms; ++k) {
      if (agent != nullptr && (now_ / kMs) % 167 == 0) {
        Command(*agent);
        last_command_ = now_;
      }
      Tick();
    }
  }

  GateConfig config_;
  GateLoop loop_;
  LoopOutput out_;
  JointArray q_{}, qd_{};
  DriverMode driver_mode_ = DriverMode::kVelocity;
  bool follow_mode_ = false;
  double lag_s_ = 0;
  int64_t now_ = 0, seq_ = 0, serial_ = 0, clears_ = 0, last_command_ = 0;
};

double Speed(const JointArray& v) {
  double s = 0;
  for (double x : v) s = std::max(s, std::abs(x));
  return s;
}

TEST(GateLoop, TheHomePoseIsInsideTheDefaultBox) {
  Vector3 p;
  Jacobian J;
  ToolPointAndJacobian(kHome, Vector3::Zero(), &p, &J);
  const CartesianLimits box = GateConfig{}.Cartesian();
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(p[k], box.box_min[k] + 0.05) << k;
    EXPECT_LT(p[k], box.box_max[k] - 0.05) << k;
  }
}

TEST(GateLoop, ASilentAgentBringsTheArmToRestWithin302And500ms) {
  ArmRig rig;
  const JointArray agent{0.3, 0, 0, 0, 0, 0, 0};
  rig.Run(1002, &agent);
  ASSERT_EQ(rig.out_.state, GateState::kOk);
  ASSERT_NEAR(rig.out_.qd[0], 0.3, 1e-9);
  const int64_t last_command = rig.last_command_;
  // No more commands: full speed until the 300 ms silence ends, then braking.
  int64_t decelerating_at = -1, rest_at = -1;
  double previous = rig.out_.qd[0];
  while (rig.now_ < last_command + 600 * kMs) {
    rig.Tick();
    if (decelerating_at < 0 && rig.out_.qd[0] < previous - 1e-12) decelerating_at = rig.now_;
    if (rest_at < 0 && Speed(rig.out_.qd) == 0.0) rest_at = rig.now_;
    previous = rig.out_.qd[0];
  }
  EXPECT_EQ(rig.out_.state, GateState::kAgentStale);
  EXPECT_GT(decelerating_at, last_command + 300 * kMs);
  EXPECT_LE(decelerating_at, last_command + 302 * kMs);
  // 0.3 rad/s at 10 rad/s^2 is 30 ms, plus the jerk ramps (2 a/j = 4 ms).
  EXPECT_LE(rest_at, last_command + 340 * kMs);
  EXPECT_EQ(rig.out_.mode, DriverMode::kVelocity);
}

TEST(GateLoop, AStateGapHoldsTheLastOutputThenFaultsAndBrakes) {
  ArmRig rig;
  const JointArray agent{0, 0.2, 0, 0, 0, 0, 0};
  rig.Run(600, &agent);
  ASSERT_EQ(rig.out_.state, GateState::kOk);
  const JointArray before = rig.out_.qd;
  for (int k = 0; k < 10; ++k) {
    rig.Tick(/*state_gap=*/true);
    EXPECT_EQ(rig.out_.qd, before) << k;  // up to 10 ms: the last output, unchanged
  }
  rig.Tick(true);  // 11 ms without state
  EXPECT_EQ(rig.out_.state, GateState::kFault);
  EXPECT_EQ(rig.out_.fault, FaultCode::kStateStale);
  EXPECT_LT(rig.out_.qd[1], before[1]);  // braking, under the limits
  EXPECT_GE(rig.out_.qd[1], before[1] - 10.0 * 0.001 - 1e-12);
  EXPECT_EQ(rig.out_.counters.state_gaps, 1);
}

TEST(GateLoop, ResumingAfterAClearedFaultStartsFromRestUnderTheJerkLimit) {
  ArmRig rig;
  const JointArray agent{0, 0, 0.4, 0, 0, 0, 0};
  rig.Run(600, &agent);
  for (int k = 0; k < 12; ++k) rig.Tick(true);
  ASSERT_EQ(rig.out_.state, GateState::kFault);
  rig.Run(1100);  // braking to rest; the fault is over 1 s old
  ASSERT_EQ(Speed(rig.out_.qd), 0.0);
  EXPECT_EQ(rig.out_.mode, DriverMode::kHold);  // at rest in FAULT: the driver holds
  rig.driver_mode_ = DriverMode::kHold;
  rig.Clear();
  rig.Tick();
  ASSERT_EQ(rig.out_.state, GateState::kHold);
  rig.Run(20);
  EXPECT_EQ(Speed(rig.out_.qd), 0.0);  // HOLD: nothing moves without a new command
  rig.Command(JointArray{0, 0, 0.4, 0, 0, 0, 0});
  rig.Tick();
  EXPECT_EQ(rig.out_.state, GateState::kOk);
  rig.driver_mode_ = DriverMode::kVelocity;
  // From rest: the first step is at most one jerk step (j dt^2 = 0.005 rad/s).
  EXPECT_LE(rig.out_.qd[2], 5000.0 * 1e-6 + 1e-12);
  double previous_v = rig.out_.qd[2], previous_a = previous_v / 0.001, max_jerk = previous_a / 0.001;
  for (int k = 0; k < 100; ++k) {
    rig.Tick();
    const double v = rig.out_.qd[2], a = (v - previous_v) / 0.001;
    EXPECT_LE(std::abs(a), 10.0 + 1e-6) << k;
    max_jerk = std::max(max_jerk, std::abs(a - previous_a) / 0.001);
    previous_v = v;
    previous_a = a;
  }
  EXPECT_LE(max_jerk, 5000.0 + 1e-3);
  EXPECT_NEAR(rig.out_.qd[2], 0.4, 1e-9);
}

TEST(GateLoop, WhileTheDriverHoldsTheRateLimiterFollowsTheMeasuredMotion) {
  ArmRig rig;
  const JointArray agent{0.3, 0, 0, 0, 0, 0, 0};
  rig.Run(600, &agent);
  // The driver holds (its own watchdog) and has brought the arm to rest.
  rig.driver_mode_ = DriverMode::kHold;
  rig.qd_ = JointArray{};
  rig.Tick();
  // The gate restarts from the measured rest, not from its last 0.3 rad/s.
  EXPECT_LE(rig.out_.qd[0], 5000.0 * 0.001 * 0.001 + 1e-12);
}

TEST(GateLoop, AfterAFaultTheOutputRunsDownOnceEvenWhenTheArmLags) {
  // An arm whose servo lags its command by 25 ms (the twin's wrist) and a
  // driver that holds when asked to: the gate's output must fall to zero and
  // stay there, not follow the lagging arm back up.
  ArmRig rig;
  const JointArray agent{0, 0, 0, 0, 0, 0, -0.25};
  rig.Run(600, &agent);
  for (int k = 0; k < 12; ++k) rig.Tick(true);  // a stale state: FAULT
  ASSERT_EQ(rig.out_.state, GateState::kFault);
  rig.follow_mode_ = true;
  rig.lag_s_ = 0.025;
  double previous = std::abs(rig.out_.qd[6]);
  for (int k = 0; k < 300; ++k) {
    rig.Tick();
    const double now = std::abs(rig.out_.qd[6]);
    EXPECT_LE(now, previous + 1e-12) << k;  // never back up
    previous = now;
  }
  EXPECT_EQ(previous, 0.0);
  EXPECT_EQ(rig.out_.mode, DriverMode::kHold);
  EXPECT_LT(std::abs(rig.qd_[6]), 0.01);  // and the arm came to rest
}

TEST(GateLoop, NoStateMeansNoMotionAndHoldMode) {
  GateConfig config;
  GateLoop loop(config);
  loop.Tick(1000);
  LoopOutput out;
  ASSERT_TRUE(loop.output().TakeNewest(&out));
  EXPECT_EQ(Speed(out.qd), 0.0);
  EXPECT_EQ(out.state, GateState::kHold);
  EXPECT_EQ(out.mode, DriverMode::kHold);
}

}  // namespace
}  // namespace ddpgfd::safety
