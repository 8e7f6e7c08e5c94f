// The gate's states, watchdogs and guards (safety/gate_supervisor.h), in
// simulated time: every expected instant is derived from the issue's
// numbers (300 / 450 ms agent, 3 / 10 ms state, 5 ms force, 250 / 100 ms
// start guard, 1 s before a clear), not read from the code.
#include <gtest/gtest.h>

#include "safety/gate_supervisor.h"
#include "safety/limits.h"

namespace ddpgfd::safety {
namespace {

constexpr int64_t kMs = 1000;  // us

// Drives a supervisor tick by tick (1 ms) with a state stream and commands.
class Rig {
 public:
  Rig() : supervisor_(SupervisorConfig{}, SawyerLimits()), force_run_(SupervisorConfig{}) {
    in_.state.q = {0.0, -0.5, 0.0, 1.0, 0.0, 0.5, 0.0};
    in_.state.mode = DriverMode::kVelocity;
  }
  // A state received now.
  void State() { Deliver(now_, now_); }
  // A state measured at `measured_us`, received at `received_us`, watched by
  // the ForceRun as the gate's state I/O thread does (the loop sees it at
  // its next Tick, unless another state arrives first).
  void Deliver(int64_t measured_us, int64_t received_us) {
    in_.state.valid = true;
    in_.state.received_us = received_us;
    in_.state.age_at_receipt_us = received_us - measured_us;
    in_.state.seq++;
    force_run_.Observe(&in_.state);
  }
  // A command received now, `age_us` old by its own timestamp.
  void Command(double qd0 = 0.1, int64_t age_us = 1 * kMs) {
    in_.command.valid = true;
    in_.command.received_us = now_;
    in_.command.age_at_receipt_us = age_us;
    in_.command.serial++;
    in_.command.qd = {qd0, 0, 0, 0, 0, 0, 0};
  }
  void Clear() { in_.clear_serial++; }
  Decision Tick() {
    in_.now_us = now_;
    last_ = supervisor_.Tick(in_);
    return last_;
  }
  // Advances to `until` (us), a tick per ms, with a state every tick when `states`.
  Decision RunUntil(int64_t until, bool states = true) {
    while (now_ < until) {
      now_ += kMs;
      if (states) State();
      Tick();
    }
    return last_;
  }
  // One tick `dt_us` after the last, with a fresh state (the loop slept).
  Decision Jump(int64_t dt_us) {
    now_ += dt_us;
    State();
    return Tick();
  }
  int64_t now() const { return now_; }
  RobotStateInput& state() { return in_.state; }
  Supervisor& supervisor() { return supervisor_; }

 private:
  Supervisor supervisor_;
  ForceRun force_run_;
  TickInput in_;
  int64_t now_ = 0;
  Decision last_;
};

// From start to OK: states from t = 0, a command every 100 ms from t = 300 ms.
void StartMoving(Rig& rig) {
  rig.State();
  rig.Tick();
  rig.RunUntil(300 * kMs);
  rig.Command();
  ASSERT_EQ(rig.Tick().state, GateState::kOk);
}

TEST(GateSupervisor, StartsInHoldAndRefusesEarlyCommands) {
  Rig rig;
  EXPECT_EQ(rig.Tick().state, GateState::kHold);
  EXPECT_FALSE(rig.Tick().run_pipeline);  // no state yet: nothing moves
  rig.State();
  rig.RunUntil(100 * kMs);
  // t = 100 ms: within the first 250 ms.
  rig.Command();
  EXPECT_EQ(rig.Tick().state, GateState::kHold);
  EXPECT_EQ(rig.supervisor().counters().rejected_start_guard, 1);
  rig.RunUntil(249 * kMs);
  rig.Command();
  EXPECT_EQ(rig.Tick().state, GateState::kHold);  // 249 ms: still refused
  rig.RunUntil(251 * kMs);
  rig.Command();
  const Decision d = rig.Tick();
  EXPECT_EQ(d.state, GateState::kOk);
  EXPECT_TRUE(d.agent_active);
  EXPECT_DOUBLE_EQ(d.u_agent[0], 0.1);
  EXPECT_EQ(rig.supervisor().counters().rejected_start_guard, 2);
}

TEST(GateSupervisor, RefusesCommandsUntilStateHasBeenFreshFor100ms) {
  Rig rig;
  rig.RunUntil(400 * kMs, /*states=*/false);  // no driver yet
  rig.RunUntil(450 * kMs);                    // state from 401 ms
  rig.Command();
  EXPECT_EQ(rig.Tick().state, GateState::kHold);  // fresh for 49 ms
  rig.RunUntil(502 * kMs);
  rig.Command();
  EXPECT_EQ(rig.Tick().state, GateState::kOk);  // fresh for 101 ms
  EXPECT_EQ(rig.supervisor().counters().rejected_start_guard, 1);
}

TEST(GateSupervisor, ANewerCommandAlwaysReplacesTheOlderOneWhileMoving) {
  Rig rig;
  StartMoving(rig);  // driving at 0.1 rad/s
  rig.RunUntil(rig.now() + 5 * kMs, /*states=*/false);  // a 5 ms state gap: fresh-state clock restarts
  rig.RunUntil(rig.now() + 1 * kMs);
  rig.Command(0.0);  // "stop", 1 ms after the gap
  const Decision d = rig.Tick();
  EXPECT_EQ(d.state, GateState::kOk);
  EXPECT_DOUBLE_EQ(d.u_agent[0], 0.0);  // taken, not refused by the start guard
  EXPECT_EQ(rig.supervisor().counters().rejected_start_guard, 0);
}

TEST(GateSupervisor, AQueuedStateIsAsOldAsItsMeasurement) {
  Rig rig;
  StartMoving(rig);
  // Delivered now, measured 11 ms ago (it waited in a receive queue).
  rig.RunUntil(rig.now() + 1 * kMs);
  rig.state().age_at_receipt_us = 11 * kMs;
  const Decision d = rig.Tick();
  EXPECT_EQ(d.state, GateState::kFault);
  EXPECT_EQ(d.fault, FaultCode::kStateStale);
}

TEST(GateSupervisor, SilentAgentGoesStaleAfter300msAndResumesOnAFreshCommand) {
  Rig rig;
  StartMoving(rig);
  const int64_t last = rig.now();
  EXPECT_EQ(rig.RunUntil(last + 300 * kMs).state, GateState::kOk);  // exactly 300 ms: still fresh
  const Decision d = rig.RunUntil(last + 301 * kMs);
  EXPECT_EQ(d.state, GateState::kAgentStale);
  EXPECT_FALSE(d.agent_active);  // the pipeline brings the arm to rest
  rig.RunUntil(last + 400 * kMs);
  rig.Command();
  EXPECT_EQ(rig.Tick().state, GateState::kOk);
}

TEST(GateSupervisor, AnOldCommandGoesStaleAt450msOfAge) {
  Rig rig;
  StartMoving(rig);
  rig.Command(0.1, 200 * kMs);  // already 200 ms old when it arrives
  const int64_t at = rig.now();
  EXPECT_EQ(rig.Tick().state, GateState::kOk);
  EXPECT_EQ(rig.RunUntil(at + 250 * kMs).state, GateState::kOk);  // 450 ms old
  EXPECT_EQ(rig.RunUntil(at + 251 * kMs).state, GateState::kAgentStale);
  // Older than 450 ms on arrival: never drives the arm.
  rig.Command(0.1, 451 * kMs);
  EXPECT_EQ(rig.Tick().state, GateState::kAgentStale);
}

TEST(GateSupervisor, StateGapHoldsTheOutputAfter3msAndFaultsAfter10ms) {
  Rig rig;
  StartMoving(rig);
  const int64_t last = rig.now();
  EXPECT_FALSE(rig.RunUntil(last + 3 * kMs, false).hold_last_output);  // 3 ms old: fresh
  Decision d = rig.RunUntil(last + 4 * kMs, false);
  EXPECT_TRUE(d.hold_last_output);
  EXPECT_EQ(d.state, GateState::kOk);
  EXPECT_EQ(rig.supervisor().counters().state_gaps, 1);
  d = rig.RunUntil(last + 10 * kMs, false);
  EXPECT_EQ(d.state, GateState::kOk);  // 10 ms: not yet
  d = rig.RunUntil(last + 11 * kMs, false);
  EXPECT_EQ(d.state, GateState::kFault);
  EXPECT_EQ(d.fault, FaultCode::kStateStale);
  EXPECT_FALSE(d.hold_last_output);  // a fault decelerates, it does not hold
  EXPECT_FALSE(d.agent_active);
  // Latched: fresh state again does not end it.
  EXPECT_EQ(rig.RunUntil(rig.now() + 500 * kMs).state, GateState::kFault);
}

TEST(GateSupervisor, ALoopStallOfMoreThan10msFaults) {
  Rig rig;
  StartMoving(rig);
  // The loop wakes 10 ms after its last tick (a state waiting for it): allowed.
  EXPECT_EQ(rig.Jump(10 * kMs).state, GateState::kOk);
  // 11 ms: the loop itself stalled.
  const Decision d = rig.Jump(11 * kMs);
  EXPECT_EQ(d.state, GateState::kFault);
  EXPECT_EQ(d.fault, FaultCode::kLoopStall);
}

TEST(GateSupervisor, ExternalForceFaultsAfter5msOverTheThreshold) {
  Rig rig;
  StartMoving(rig);
  // One state at 40 N, then normal: no fault.
  rig.state().f_ext = {40, 0, 0, 0, 0, 0};
  rig.RunUntil(rig.now() + 1 * kMs);
  rig.state().f_ext = {};
  EXPECT_EQ(rig.RunUntil(rig.now() + 20 * kMs).state, GateState::kOk);
  // 40 N from the state received at t0: fault at the state received at t0 + 5 ms.
  rig.state().f_ext = {0, 40, 0, 0, 0, 0};
  rig.RunUntil(rig.now() + 1 * kMs);
  const int64_t t0 = rig.now();
  EXPECT_EQ(rig.RunUntil(t0 + 4 * kMs).state, GateState::kOk);
  const Decision d = rig.RunUntil(t0 + 5 * kMs);
  EXPECT_EQ(d.state, GateState::kFault);
  EXPECT_EQ(d.fault, FaultCode::kForce);
  // A joint torque over its threshold (joint 6: 4.5 N m) faults the same way.
  Rig torque;
  StartMoving(torque);
  torque.state().tau_ext[6] = 5.0;
  torque.RunUntil(torque.now() + 1 * kMs);
  EXPECT_EQ(torque.RunUntil(torque.now() + 5 * kMs).fault, FaultCode::kForce);
}

// Moving, then a 40 N push from the next tick on: returns that tick (t0),
// reached with no state delivered yet.
int64_t PushFromNextTick(Rig& rig) {
  StartMoving(rig);
  rig.state().f_ext = {40, 0, 0, 0, 0, 0};
  const int64_t t0 = rig.now() + kMs;
  rig.RunUntil(t0, false);
  return t0;
}

TEST(GateSupervisor, ForceRunIsTimedByTheDriversMeasurementsNotByDelivery) {
  Rig rig;
  // The first state over the threshold, measured at t0, arrives 0.8 ms late
  // (seen at the tick t0 + 1 ms); the states after it arrive on time.
  const int64_t t0 = PushFromNextTick(rig);
  rig.RunUntil(t0 + kMs, false);
  rig.Deliver(t0, t0 + 800);
  EXPECT_EQ(rig.Tick().state, GateState::kOk);
  // Measured 4 ms over: no fault. The state measured at t0 + 5 ms completes
  // the 5 ms (timed by receipt, the run would be 4.2 ms long there).
  EXPECT_EQ(rig.RunUntil(t0 + 4 * kMs).state, GateState::kOk);
  const Decision d = rig.RunUntil(t0 + 5 * kMs);
  EXPECT_EQ(d.state, GateState::kFault);
  EXPECT_EQ(d.fault, FaultCode::kForce);
  EXPECT_EQ(rig.supervisor().state_since_us(), t0 + 5 * kMs);  // the time the completing state arrived
}

TEST(GateSupervisor, ForceRunAllowsMicrosecondsOfJitterInTheStampsButNotAPeriod) {
  Rig rig;
  // The run's first state stamped 30 us late, the one 5 periods on 10 us
  // late: 4.98 ms apart, and still the run's end.
  const int64_t t0 = PushFromNextTick(rig);
  rig.Deliver(t0 + 30, t0 + 100);
  EXPECT_EQ(rig.Tick().state, GateState::kOk);
  for (int k = 1; k <= 4; ++k) {
    rig.RunUntil(t0 + k * kMs, false);
    rig.Deliver(t0 + k * kMs, t0 + k * kMs);
    EXPECT_EQ(rig.Tick().state, GateState::kOk) << k;
  }
  rig.RunUntil(t0 + 5 * kMs, false);
  rig.Deliver(t0 + 5 * kMs + 10, t0 + 5 * kMs + 60);
  EXPECT_EQ(rig.Tick().fault, FaultCode::kForce);
  // 4.4 ms of run (a state between ticks) is not 5 ms.
  Rig early;
  StartMoving(early);
  early.state().f_ext = {40, 0, 0, 0, 0, 0};
  const int64_t t1 = early.now() + kMs;
  early.RunUntil(t1, false);
  early.Deliver(t1, t1);
  early.Tick();
  early.RunUntil(t1 + 4 * kMs, false);
  early.Deliver(t1 + 4400, t1 + 4400);
  EXPECT_EQ(early.Tick().state, GateState::kOk);
}

TEST(GateSupervisor, ForceRunStartsAtAStateTheLoopNeverSaw) {
  Rig rig;
  // The states measured at t0 and t0 + 1 ms both arrive before the tick at
  // t0 + 1 ms: the loop sees only the second, the run began at the first.
  const int64_t t0 = PushFromNextTick(rig);
  rig.Deliver(t0, t0 + 300);
  rig.RunUntil(t0 + kMs, false);
  rig.Deliver(t0 + kMs, t0 + kMs);
  EXPECT_EQ(rig.Tick().state, GateState::kOk);
  EXPECT_EQ(rig.RunUntil(t0 + 4 * kMs).state, GateState::kOk);
  EXPECT_EQ(rig.RunUntil(t0 + 5 * kMs).fault, FaultCode::kForce);  // not a state period later
  // A state under the threshold ends the run: the next one starts anew.
  Rig again;
  StartMoving(again);
  again.state().f_ext = {40, 0, 0, 0, 0, 0};
  again.RunUntil(again.now() + 3 * kMs);
  again.state().f_ext = {};
  again.Deliver(again.now(), again.now());  // unseen by the loop
  again.state().f_ext = {40, 0, 0, 0, 0, 0};
  const int64_t t1 = again.now() + kMs;
  EXPECT_EQ(again.RunUntil(t1 + 4 * kMs).state, GateState::kOk);
  EXPECT_EQ(again.RunUntil(t1 + 5 * kMs).fault, FaultCode::kForce);
}

TEST(GateSupervisor, ClearNeedsAnOldFaultRestAndTheCauseGoneThenHoldsUntilANewCommand) {
  Rig rig;
  StartMoving(rig);
  rig.state().f_ext = {0, 0, 50, 0, 0, 0};
  rig.RunUntil(rig.now() + 6 * kMs);
  ASSERT_EQ(rig.Tick().fault, FaultCode::kForce);
  const int64_t fault_at = rig.supervisor().state_since_us();
  // Cause present, too young: refused.
  rig.RunUntil(fault_at + 1100 * kMs);
  rig.Clear();
  EXPECT_EQ(rig.Tick().state, GateState::kFault);
  EXPECT_EQ(rig.supervisor().counters().clears_refused, 1);
  // Cause gone but still moving: refused.
  rig.state().f_ext = {};
  rig.state().qd[3] = 0.05;
  rig.RunUntil(rig.now() + 1 * kMs);
  rig.Clear();
  EXPECT_EQ(rig.Tick().state, GateState::kFault);
  EXPECT_EQ(rig.supervisor().counters().clears_refused, 2);
  // At rest, cause gone, 1 s old: granted, to HOLD.
  rig.state().qd = {};
  rig.RunUntil(rig.now() + 1 * kMs);
  rig.Command();  // a command sent before the clear...
  rig.Clear();
  Decision d = rig.Tick();
  EXPECT_EQ(d.state, GateState::kHold);
  EXPECT_EQ(d.fault, FaultCode::kNone);
  EXPECT_EQ(rig.supervisor().counters().clears_granted, 1);
  // ...does not start the arm; the next one does.
  EXPECT_EQ(rig.RunUntil(rig.now() + 50 * kMs).state, GateState::kHold);
  rig.Command();
  EXPECT_EQ(rig.Tick().state, GateState::kOk);
}

TEST(GateSupervisor, AClearWithinTheFirstSecondIsRefused) {
  Rig rig;
  StartMoving(rig);
  rig.RunUntil(rig.now() + 12 * kMs, /*states=*/false);  // stale state: fault
  ASSERT_EQ(rig.Tick().fault, FaultCode::kStateStale);
  const int64_t fault_at = rig.supervisor().state_since_us();
  rig.RunUntil(fault_at + 999 * kMs);
  rig.Clear();
  EXPECT_EQ(rig.Tick().state, GateState::kFault);
  rig.RunUntil(fault_at + 1000 * kMs);
  rig.Clear();
  EXPECT_EQ(rig.Tick().state, GateState::kHold);
}

TEST(GateSupervisor, DriverFaultLatchesAndHardLimitNeedsTheArmBack) {
  Rig rig;
  StartMoving(rig);
  rig.state().mode = DriverMode::kFault;
  const Decision d = rig.RunUntil(rig.now() + 1 * kMs);
  EXPECT_EQ(d.fault, FaultCode::kDriverFault);

  Rig limit;
  StartMoving(limit);
  limit.supervisor().ReportPipelineFault(PipelineFault::kHardLimit, limit.now());
  EXPECT_EQ(limit.Tick().fault, FaultCode::kHardLimit);
  const JointLimits l = SawyerLimits();
  limit.state().q[0] = l.q_max[0] - 0.01;  // past the 0.02 rad hard margin
  limit.RunUntil(limit.now() + 1500 * kMs);
  limit.Clear();
  EXPECT_EQ(limit.Tick().state, GateState::kFault);
  limit.state().q[0] = l.q_max[0] - 0.05;
  limit.RunUntil(limit.now() + 1 * kMs);
  limit.Clear();
  EXPECT_EQ(limit.Tick().state, GateState::kHold);
}

TEST(GateSupervisor, RestartsFromTheMeasuredMotionOnlyWhenCommandingMotion) {
  Rig rig;
  StartMoving(rig);
  rig.state().mode = DriverMode::kHold;  // the driver held (its own watchdog)
  EXPECT_TRUE(rig.RunUntil(rig.now() + 1 * kMs).reseed_motion);  // OK: resume from where the arm is
  rig.state().f_ext = {0, 0, 50, 0, 0, 0};
  const Decision d = rig.RunUntil(rig.now() + 6 * kMs);
  ASSERT_EQ(d.state, GateState::kFault);
  EXPECT_FALSE(d.reseed_motion);  // FAULT: the output runs down on its own
}

TEST(GateSupervisor, CommandModeAsksTheDriverToHoldOnlyAtRest) {
  const JointArray zero{}, tiny{0, 1e-25, 0, 0, 0, 0, -1e-30}, moving{0, 0, 0.1, 0, 0, 0, 0};
  EXPECT_EQ(CommandMode(GateState::kOk, zero, 0.01), DriverMode::kVelocity);
  EXPECT_EQ(CommandMode(GateState::kAgentStale, zero, 0.01), DriverMode::kVelocity);
  EXPECT_EQ(CommandMode(GateState::kHold, zero, 0.01), DriverMode::kHold);
  EXPECT_EQ(CommandMode(GateState::kFault, zero, 0.01), DriverMode::kHold);
  // At rest by the measured motion's standard, not bit for bit.
  EXPECT_EQ(CommandMode(GateState::kHold, tiny, 0.01), DriverMode::kHold);
  EXPECT_EQ(CommandMode(GateState::kFault, tiny, 0.01), DriverMode::kHold);
  EXPECT_EQ(CommandMode(GateState::kFault, moving, 0.01), DriverMode::kVelocity);  // still braking
}

}  // namespace
}  // namespace ddpgfd::safety
