// The driver's watchdog and mode protocol (robot_driver/driver_watchdog.h),
// tick by tick, against numbers derived by hand: a_max 10 rad/s^2 and 1 ms
// ticks make a hold's step 2 * 10 * 0.001 = 0.02 rad/s per tick.
#include "robot_driver/driver_watchdog.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "lcmtypes/ddpgfd_msgs/robot_command_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_state_t.hpp"

namespace ddpgfd::robot_driver {
namespace {

constexpr int64_t kMs = 1'000'000;

JointArray Filled(double v) {
  JointArray a{};
  a.fill(v);
  return a;
}

WatchdogInput VelocityCommand(int64_t age_ns, double qd) {
  WatchdogInput in;
  in.has_command = true;
  in.command_age_ns = age_ns;
  in.command_mode = DriverMode::kVelocity;
  in.command_qd = Filled(qd);
  return in;
}

TEST(DriverWatchdog, ModesAreTheMessagesNumbers) {
  using S = ddpgfd_msgs::robot_state_t;
  using C = ddpgfd_msgs::robot_command_t;
  static_assert(static_cast<int8_t>(DriverMode::kIdle) == S::MODE_IDLE);
  static_assert(static_cast<int8_t>(DriverMode::kVelocity) == S::MODE_VELOCITY);
  static_assert(static_cast<int8_t>(DriverMode::kHold) == S::MODE_HOLD);
  static_assert(static_cast<int8_t>(DriverMode::kFault) == S::MODE_FAULT);
  // Values, not references: the generated constants have no definition to bind to.
  const int8_t velocity = S::MODE_VELOCITY, hold = S::MODE_HOLD, idle = S::MODE_IDLE, fault = S::MODE_FAULT;
  EXPECT_EQ(CommandModeFromWire(velocity), DriverMode::kVelocity);
  EXPECT_EQ(CommandModeFromWire(hold), DriverMode::kHold);
  static_assert(sizeof(C{}.mode) == sizeof(int8_t));
  // Anything else a command could carry stops the arm; it never moves it.
  for (const int8_t other : {idle, fault, int8_t{42}, int8_t{-1}}) {
    EXPECT_EQ(CommandModeFromWire(other), DriverMode::kHold) << int{other};
  }
}

TEST(DriverWatchdog, RampFromOneRadPerSecondEndsAfterExactlyFiftyTicks) {
  const WatchdogConfig c;
  JointArray v = Filled(1.0);
  v[3] = -1.0;  // the other sign decelerates the same
  for (int tick = 1; tick <= 50; ++tick) {
    v = RampToZero(v, c);
    const double expected = tick == 50 ? 0.0 : 1.0 - 0.02 * tick;
    EXPECT_NEAR(v[0], expected, 1e-12) << "tick " << tick;
    EXPECT_NEAR(v[3], -expected, 1e-12) << "tick " << tick;
    if (tick < 50) {
      EXPECT_GT(v[0], 0.0) << "tick " << tick;
    }
  }
  EXPECT_EQ(v[0], 0.0);  // exactly zero at 50 ms, not a rounding residue
  EXPECT_EQ(v[3], 0.0);
  EXPECT_EQ(RampToZero(v, c), Filled(0.0));  // and it stays there
}

TEST(DriverWatchdog, RampUsesEachJointsLimit) {
  WatchdogConfig c;
  c.a_max = {10, 5, 10, 10, 10, 10, 1};
  const JointArray v = RampToZero(Filled(0.5), c);
  EXPECT_NEAR(v[0], 0.48, 1e-12);   // 2 * 10 * 1 ms
  EXPECT_NEAR(v[1], 0.49, 1e-12);   // 2 * 5 * 1 ms
  EXPECT_NEAR(v[6], 0.498, 1e-12);  // 2 * 1 * 1 ms
  // A velocity within one step becomes exactly zero.
  EXPECT_EQ(RampToZero(Filled(0.015), WatchdogConfig{})[0], 0.0);
  // Garbage decelerates from zero, never from NaN.
  JointArray bad = Filled(0.0);
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(RampToZero(bad, WatchdogConfig{})[2], 0.0);
}

TEST(DriverWatchdog, FreshVelocityCommandIsAppliedAsItIs) {
  const WatchdogConfig c;
  WatchdogInput in = VelocityCommand(0, 0.7);
  in.mode = DriverMode::kHold;  // HOLD -> VELOCITY at once: the gate limits the rate
  const WatchdogOutput out = StepWatchdog(c, in);
  EXPECT_EQ(out.mode, DriverMode::kVelocity);
  EXPECT_EQ(out.qd, Filled(0.7));
  EXPECT_EQ(out.fault, FaultCause::kNone);
}

TEST(DriverWatchdog, HoldAtFiveMillisecondsFaultAtTwenty) {
  const WatchdogConfig c;
  auto at = [&](int64_t age_ns) {
    WatchdogInput in = VelocityCommand(age_ns, 1.0);
    in.mode = DriverMode::kVelocity;
    in.applied = Filled(1.0);
    return StepWatchdog(c, in);
  };
  const WatchdogOutput four = at(4 * kMs);
  EXPECT_EQ(four.mode, DriverMode::kVelocity);  // 4 ms without a command: still the command
  EXPECT_EQ(four.qd, Filled(1.0));
  const WatchdogOutput almost = at(5 * kMs - 1);
  EXPECT_EQ(almost.mode, DriverMode::kVelocity);
  const WatchdogOutput five = at(5 * kMs);
  EXPECT_EQ(five.mode, DriverMode::kHold);
  EXPECT_TRUE(five.silence_hold);
  EXPECT_NEAR(five.qd[0], 0.98, 1e-12);  // decelerating at 2 a_max
  const WatchdogOutput nineteen = at(20 * kMs - 1);
  EXPECT_EQ(nineteen.mode, DriverMode::kHold);
  const WatchdogOutput twenty = at(20 * kMs);
  EXPECT_EQ(twenty.mode, DriverMode::kFault);
  EXPECT_EQ(twenty.fault, FaultCause::kCommandTimeout);
  EXPECT_NEAR(twenty.qd[0], 0.98, 1e-12);  // a fault decelerates the same way
}

TEST(DriverWatchdog, HoldCommandDeceleratesAndHolds) {
  const WatchdogConfig c;
  WatchdogInput in;
  in.mode = DriverMode::kVelocity;
  in.applied = Filled(-0.5);
  in.has_command = true;
  in.command_mode = DriverMode::kHold;
  in.command_qd = Filled(3.0);  // ignored: HOLD means zero
  const WatchdogOutput out = StepWatchdog(c, in);
  EXPECT_EQ(out.mode, DriverMode::kHold);
  EXPECT_NEAR(out.qd[0], -0.48, 1e-12);
  EXPECT_FALSE(out.silence_hold);  // commanded, not a lost link
}

TEST(DriverWatchdog, FaultLatchesAgainstVelocityCommands) {
  const WatchdogConfig c;
  WatchdogInput in = VelocityCommand(0, 1.5);
  in.mode = DriverMode::kFault;
  in.applied = Filled(0.3);
  for (int tick = 0; tick < 100; ++tick) {
    const WatchdogOutput out = StepWatchdog(c, in);
    ASSERT_EQ(out.mode, DriverMode::kFault) << "tick " << tick;
    EXPECT_FALSE(out.fault_reset);
    EXPECT_EQ(out.fault, FaultCause::kNone);  // latched, not entered again
    EXPECT_LE(std::abs(out.qd[0]), std::abs(in.applied[0]));
    in.applied = out.qd;
  }
  EXPECT_EQ(in.applied, Filled(0.0));  // it came to rest and stayed there
}

TEST(DriverWatchdog, HoldCommandAtRestResetsTheFault) {
  const WatchdogConfig c;
  WatchdogInput in;
  in.mode = DriverMode::kFault;
  in.has_command = true;
  in.command_age_ns = 1 * kMs;
  in.command_mode = DriverMode::kHold;
  in.measured_qd = Filled(0.009);  // every |qd| < 0.01: at rest
  EXPECT_TRUE(FaultResetRequested(c, in));
  const WatchdogOutput out = StepWatchdog(c, in);
  EXPECT_EQ(out.mode, DriverMode::kHold);
  EXPECT_TRUE(out.fault_reset);
  EXPECT_EQ(out.qd, Filled(0.0));

  // Not at rest (one joint), the ramp not finished, a stale command, a
  // velocity command, a backend fault: the fault stays.
  WatchdogInput moving = in;
  moving.measured_qd[5] = 0.01;
  EXPECT_EQ(StepWatchdog(c, moving).mode, DriverMode::kFault);
  WatchdogInput ramping = in;
  ramping.applied[0] = 0.02;
  EXPECT_EQ(StepWatchdog(c, ramping).mode, DriverMode::kFault);
  WatchdogInput stale = in;
  stale.command_age_ns = 5 * kMs;
  EXPECT_EQ(StepWatchdog(c, stale).mode, DriverMode::kFault);
  WatchdogInput velocity = in;
  velocity.command_mode = DriverMode::kVelocity;
  EXPECT_EQ(StepWatchdog(c, velocity).mode, DriverMode::kFault);
  WatchdogInput backend = in;
  backend.backend_fault = true;
  EXPECT_EQ(StepWatchdog(c, backend).mode, DriverMode::kFault);
  WatchdogInput nan = in;
  nan.measured_qd[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(StepWatchdog(c, nan).mode, DriverMode::kFault);
}

TEST(DriverWatchdog, BackendFaultFaults) {
  const WatchdogConfig c;
  WatchdogInput in = VelocityCommand(0, 1.0);
  in.mode = DriverMode::kVelocity;
  in.applied = Filled(1.0);
  in.backend_fault = true;
  const WatchdogOutput out = StepWatchdog(c, in);
  EXPECT_EQ(out.mode, DriverMode::kFault);
  EXPECT_EQ(out.fault, FaultCause::kBackend);
  EXPECT_NEAR(out.qd[0], 0.98, 1e-12);
}

TEST(DriverWatchdog, NoCommandYetHoldsWithoutFaulting) {
  const WatchdogConfig c;
  WatchdogInput in;  // HOLD, never commanded
  in.command_age_ns = 3600LL * 1000 * kMs;
  const WatchdogOutput out = StepWatchdog(c, in);
  EXPECT_EQ(out.mode, DriverMode::kHold);
  EXPECT_EQ(out.fault, FaultCause::kNone);
  EXPECT_FALSE(out.silence_hold);
}

TEST(DriverWatchdog, StoppingAndNonFiniteCommandsHold) {
  const WatchdogConfig c;
  WatchdogInput stopping = VelocityCommand(0, 1.0);
  stopping.mode = DriverMode::kVelocity;
  stopping.applied = Filled(1.0);
  stopping.stopping = true;
  EXPECT_EQ(StepWatchdog(c, stopping).mode, DriverMode::kHold);
  EXPECT_NEAR(StepWatchdog(c, stopping).qd[0], 0.98, 1e-12);
  WatchdogInput nan = VelocityCommand(0, 1.0);
  nan.command_qd[4] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(StepWatchdog(c, nan).mode, DriverMode::kHold);
}

// A whole episode, one tick per millisecond: a VELOCITY command of 1 rad/s
// received at t = 0 and nothing after it, then (at rest) a HOLD command.
TEST(DriverWatchdog, SilentGateTimeline) {
  const WatchdogConfig c;
  WatchdogInput in = VelocityCommand(0, 1.0);
  int64_t first_hold = -1, first_fault = -1, at_rest = -1;
  for (int64_t t = 1; t <= 80; ++t) {
    in.command_age_ns = t * kMs;
    in.measured_qd = in.applied;  // a perfect servo
    const WatchdogOutput out = StepWatchdog(c, in);
    if (t <= 4) {
      EXPECT_EQ(out.mode, DriverMode::kVelocity) << t;
      EXPECT_EQ(out.qd, Filled(1.0)) << t;
    }
    if (out.mode == DriverMode::kHold && first_hold < 0) first_hold = t;
    if (out.mode == DriverMode::kFault && first_fault < 0) first_fault = t;
    if (out.qd == Filled(0.0) && at_rest < 0) at_rest = t;
    in.mode = out.mode;
    in.applied = out.qd;
  }
  EXPECT_EQ(first_hold, 5);
  EXPECT_EQ(first_fault, 20);
  EXPECT_EQ(at_rest, 54);  // 50 ramp ticks from t = 5
  EXPECT_EQ(in.mode, DriverMode::kFault);
  // The gate comes back with HOLD: the fault resets, then VELOCITY works again.
  in.command_age_ns = 0;
  in.command_mode = DriverMode::kHold;
  in.measured_qd = Filled(0.0);
  const WatchdogOutput reset = StepWatchdog(c, in);
  EXPECT_TRUE(reset.fault_reset);
  EXPECT_EQ(reset.mode, DriverMode::kHold);
  in.mode = reset.mode;
  in.command_mode = DriverMode::kVelocity;
  in.command_qd = Filled(0.1);
  EXPECT_EQ(StepWatchdog(c, in).mode, DriverMode::kVelocity);
}

}  // namespace
}  // namespace ddpgfd::robot_driver
