#pragma once

#include <array>
#include <cstdint>

#include "safety/limits.h"
#include "safety/pipeline.h"

namespace ddpgfd::safety {

// The gate's states and watchdogs (DESIGN.md "Safety", docs/SAFETY.md): a
// pure state machine run once per tick before the pipeline. It decides
// whether the agent's command may drive the pipeline, when the last output
// is held, which fault latches, and whether an operator's clear is granted.
// Times are the loop's monotonic microseconds. No allocation, locks or I/O.

// The values are safety_status_t's STATE_*.
enum class GateState : int8_t { kHold = 0, kOk = 1, kAgentStale = 2, kFault = 3 };

// Latched faults (safety_status_t.fault_code). Listed in docs/SAFETY.md.
enum class FaultCode : int32_t {
  kNone = 0,
  kStateStale = 1,    // no robot state for more than state_fault_us
  kForce = 2,         // external force or joint torque over its threshold for force_time_us
  kHardLimit = 3,     // a joint past its hard margin
  kStateInvalid = 4,  // the robot state has a non-finite position
  kDriverFault = 5,   // the driver reported MODE_FAULT
  kOutputInvalid = 6, // the pipeline produced a non-finite output (cannot happen by construction)
  kLoopStall = 7,     // the gate's own loop did not run for more than loop_stall_us
};
const char* FaultName(FaultCode code);

// The driver's modes as robot_state_t reports them (MODE_*; the gate's I/O
// checks the two agree).
enum class DriverMode : int8_t { kIdle = 0, kVelocity = 1, kHold = 2, kFault = 3 };
const char* StateName(GateState state);

struct SupervisorConfig {
  int64_t agent_silence_us = 300'000;  // no new command for this long: AGENT_STALE
  int64_t agent_max_age_us = 450'000;  // a command older than this (its own timestamp): AGENT_STALE
  int64_t state_hold_us = 3'000;       // state older: hold the last output, count a gap
  int64_t state_fault_us = 10'000;     // state older: FAULT_STATE_STALE
  int64_t loop_stall_us = 10'000;      // the loop itself slept this long: FAULT_LOOP_STALL
  int64_t force_time_us = 5'000;       // force over its threshold this long: FAULT_FORCE
  double max_force_n = 30.0;           // |f_ext| (force part) threshold, N
  // |tau_ext| thresholds per joint, N m. Drake's iiwa driver freezes at
  // 60 N m x [1,1,1,.5,.2,.2,.1] (../shared/facts/realtime.md); here half of
  // each of the Sawyer's effort limits [80,80,40,40,9,9,9] N m.
  JointArray max_tau_ext{40.0, 40.0, 20.0, 20.0, 4.5, 4.5, 4.5};
  int64_t start_guard_us = 250'000;    // commands in the first 250 ms after start are refused
  // and, in HOLD (at start, after a clear), before 100 ms of fresh state
  int64_t fresh_state_before_commands_us = 100'000;
  int64_t clear_min_fault_age_us = 1'000'000;        // a fault is at least 1 s old before it clears
  double rest_speed = 0.01;            // rad/s: every joint below this is "at rest"
};

// The newest of each input at this tick, with the loop's receive times.
struct RobotStateInput {
  bool valid = false;          // a state has arrived since start
  int64_t received_us = 0;     // monotonic receive time of the newest
  // Receive wall time - the driver's measurement time (same host clock; a
  // state that waited in a queue is as old as its measurement, not its
  // delivery). Negative values count as 0.
  int64_t age_at_receipt_us = 0;
  int64_t seq = 0;
  DriverMode mode = DriverMode::kIdle;
  JointArray q{}, qd{}, tau_ext{};
  std::array<double, 6> f_ext{};
  // The measurement time (this loop's clock) of the first state of the run
  // over the force thresholds that this state ends, from a ForceRun that saw
  // every state; -1 when this state is not over (or nothing watched).
  int64_t force_over_since_us = -1;
};
struct AgentCommandInput {
  bool valid = false;
  int64_t received_us = 0;
  int64_t age_at_receipt_us = 0;  // receive wall time - the command's utime
  int64_t serial = 0;             // increases with every accepted command (the I/O thread's count)
  JointArray qd{};
};

struct TickInput {
  int64_t now_us = 0;
  RobotStateInput state;
  AgentCommandInput command;
  int64_t clear_serial = 0;  // increases with every authentic operator clear
};

struct Decision {
  GateState state = GateState::kHold;
  FaultCode fault = FaultCode::kNone;
  bool run_pipeline = false;      // false until the first state: the output stays 0
  bool agent_active = false;      // the agent's command (u_agent) drives the pipeline
  JointArray u_agent{};
  bool hold_last_output = false;  // state 3..10 ms old: repeat the last output
  // In OK or AGENT_STALE while the driver is not following (it holds): the
  // rate limiter restarts from the measured motion, so commanding resumes
  // without a jump.
  bool reseed_motion = false;
};

// Counters the status reports (the loop's thread writes them).
struct SupervisorCounters {
  int64_t commands_used = 0;        // fresh commands taken by the pipeline
  int64_t rejected_start_guard = 0; // commands too early or before fresh state
  int64_t state_gaps = 0;           // gaps of more than state_hold_us in the state stream
  int64_t clears_granted = 0, clears_refused = 0;
};

// One state over the force thresholds: |f_ext| (force part) or a joint's
// |tau_ext| (NaN counts as over).
bool ForceOver(const SupervisorConfig& config, const RobotStateInput& s);

// The run of states over the force thresholds, watched on every state the
// driver sends (the gate's state I/O thread). The loop sees only the newest
// state at each tick, so two states arriving within one tick would hide the
// run's first from it: measured on the twin, a 40 N push then faulted a
// state period late (6.1 ms instead of 5.2). Pure; no allocation.
class ForceRun {
 public:
  explicit ForceRun(const SupervisorConfig& config) : config_(config) {}
  // Sets s->force_over_since_us.
  void Observe(RobotStateInput* s);

 private:
  SupervisorConfig config_;
  int64_t since_us_ = -1;
};

class Supervisor {
 public:
  Supervisor(const SupervisorConfig& config, const JointLimits& limits) : config_(config), limits_(limits) {}

  Decision Tick(const TickInput& in);
  // After the pipeline ran: its own fault (hard limit, non-finite state or output) latches.
  void ReportPipelineFault(PipelineFault fault, int64_t now_us);
  GateState state() const { return state_; }
  FaultCode fault() const { return fault_; }
  int64_t state_since_us() const { return state_since_us_; }
  const SupervisorCounters& counters() const { return counters_; }

 private:
  void Enter(GateState state, int64_t now_us);
  void Latch(FaultCode code, int64_t now_us);
  void TakeCommand(const TickInput& in);
  void WatchForce(const RobotStateInput& s);
  void HandleClear(const TickInput& in, bool state_fresh);
  bool CauseGone(const RobotStateInput& s) const;
  bool CommandFresh(int64_t now_us) const;

  SupervisorConfig config_;
  JointLimits limits_;
  GateState state_ = GateState::kHold;
  FaultCode fault_ = FaultCode::kNone;
  int64_t started_us_ = -1, state_since_us_ = 0, last_tick_us_ = -1;
  int64_t fresh_since_us_ = -1;      // state continuously fresh since (-1: not fresh)
  int64_t force_over_since_us_ = -1, force_state_seq_ = -1;
  DriverMode last_driver_mode_ = DriverMode::kIdle;
  int64_t last_command_serial_ = 0;  // the newest command looked at
  AgentCommandInput accepted_{};     // the newest command that passed the start guard
  int64_t hold_entered_serial_ = 0;  // commands up to this serial cannot start motion from HOLD
  int64_t last_clear_serial_ = 0;
  SupervisorCounters counters_;
};

// The mode the gate asks of the driver: velocity while it commands motion
// (or is still bringing the arm to rest), hold in HOLD or FAULT once every
// joint of the output is below `rest_speed` (the driver then holds, and
// resets a fault of its own). Not "exactly zero": the rate limiter restarts
// from the measured motion, which at rest is 1e-20 rad/s, not 0.
DriverMode CommandMode(GateState state, const JointArray& output, double rest_speed);

}  // namespace ddpgfd::safety
