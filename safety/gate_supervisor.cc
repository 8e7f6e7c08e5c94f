#include "safety/gate_supervisor.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ddpgfd::safety {

const char* FaultName(FaultCode code) {
  switch (code) {
    case FaultCode::kNone: return "none";
    case FaultCode::kStateStale: return "FAULT_STATE_STALE";
    case FaultCode::kForce: return "FAULT_FORCE";
    case FaultCode::kHardLimit: return "FAULT_HARD_LIMIT";
    case FaultCode::kStateInvalid: return "FAULT_STATE_INVALID";
    case FaultCode::kDriverFault: return "FAULT_DRIVER";
    case FaultCode::kOutputInvalid: return "FAULT_OUTPUT_INVALID";
    case FaultCode::kLoopStall: return "FAULT_LOOP_STALL";
  }
  return "unknown";
}

const char* StateName(GateState state) {
  switch (state) {
    case GateState::kHold: return "HOLD";
    case GateState::kOk: return "OK";
    case GateState::kAgentStale: return "AGENT_STALE";
    case GateState::kFault: return "FAULT";
  }
  return "unknown";
}

namespace {

bool AtRest(const JointArray& qd, double rest_speed) {
  return std::all_of(qd.begin(), qd.end(), [&](double v) { return std::abs(v) < rest_speed; });
}

}  // namespace

void Supervisor::Enter(GateState state, int64_t now_us) {
  state_ = state;
  state_since_us_ = now_us;
}

void Supervisor::Latch(FaultCode code, int64_t now_us) {
  if (state_ == GateState::kFault) return;  // the first cause is the one reported
  fault_ = code;
  Enter(GateState::kFault, now_us);
}

bool ForceOver(const SupervisorConfig& config, const RobotStateInput& s) {
  const double force = std::sqrt(s.f_ext[0] * s.f_ext[0] + s.f_ext[1] * s.f_ext[1] + s.f_ext[2] * s.f_ext[2]);
  if (!(force <= config.max_force_n)) return true;  // NaN counts as over
  for (size_t j = 0; j < kJoints; ++j) {
    if (!(std::abs(s.tau_ext[j]) <= config.max_tau_ext[j])) return true;
  }
  return false;
}

namespace {
constexpr int64_t kStampJitterUs = 500;  // allowed in the driver's state stamps
// The driver's measurement time on the loop's clock.
int64_t MeasuredUs(const RobotStateInput& s) { return s.received_us - s.age_at_receipt_us; }
}  // namespace

void ForceRun::Observe(RobotStateInput* s) {
  if (!ForceOver(config_, *s)) {
    since_us_ = -1;
  } else if (since_us_ < 0 || MeasuredUs(*s) < since_us_) {
    since_us_ = MeasuredUs(*s);
  }
  s->force_over_since_us = since_us_;
}

// Over the thresholds for force_time_us of the arm's own time: one state
// over is not enough, a run of them is. The run is timed by the driver's
// measurement times (receive time minus age at receipt: the driver's stamp
// on this loop's clock), not by receive times: delivery jitter on the
// first state of the run would otherwise add a whole state period now and
// then (measured on the twin: 5.2 ms or 6.1-7.3 ms for the same push).
// The run a ForceRun on every state reports is the one that counts (it saw
// the states the loop missed, over or under); the loop's own run of the
// states it sees stands in where nothing watched.
void Supervisor::WatchForce(const RobotStateInput& s) {
  if (s.seq == force_state_seq_) return;
  force_state_seq_ = s.seq;
  if (!ForceOver(config_, s)) {
    force_over_since_us_ = -1;
    return;
  }
  const int64_t measured_us = MeasuredUs(s);
  if (force_over_since_us_ < 0 || measured_us < force_over_since_us_) force_over_since_us_ = measured_us;
  const int64_t since_us = s.force_over_since_us >= 0 ? s.force_over_since_us : force_over_since_us_;
  // The driver stamps each state when its tick wakes, some microseconds
  // late: the state 5 periods after the run's first can be stamped 4.98 ms
  // after it (measured on the twin: the fault then came a period later, in
  // 6.1-6.2 ms instead of 5.2). Half a 1 kHz period absorbs that jitter.
  if (measured_us - since_us >= config_.force_time_us - kStampJitterUs) Latch(FaultCode::kForce, s.received_us);
}

void Supervisor::TakeCommand(const TickInput& in) {
  if (!in.command.valid || in.command.serial == last_command_serial_) return;
  last_command_serial_ = in.command.serial;
  // The start command guard: a controller left running from an earlier run
  // (drake-iiwa-driver #33) is already sending when the gate starts; its
  // commands land in the first 250 ms or before the state has been fresh
  // for 100 ms, and are refused. The fresh-state part holds motion back in
  // HOLD only: once moving, a newer command must always replace the older
  // one (a refused "stop" would leave the last velocity driving the arm).
  const int64_t now = in.now_us;
  const bool too_early = now - started_us_ < config_.start_guard_us;
  const bool state_unsettled = state_ == GateState::kHold &&
                               (fresh_since_us_ < 0 || now - fresh_since_us_ < config_.fresh_state_before_commands_us);
  if (too_early || state_unsettled) {
    counters_.rejected_start_guard++;
    return;
  }
  accepted_ = in.command;
  counters_.commands_used++;
}

bool Supervisor::CommandFresh(int64_t now_us) const {
  if (!accepted_.valid) return false;
  const int64_t since = now_us - accepted_.received_us;
  return since <= config_.agent_silence_us && accepted_.age_at_receipt_us + since <= config_.agent_max_age_us;
}

bool Supervisor::CauseGone(const RobotStateInput& s) const {
  switch (fault_) {
    case FaultCode::kForce: return !ForceOver(config_, s);
    case FaultCode::kHardLimit:
      for (int j = 0; j < kJoints; ++j) {
        const double q = s.q[static_cast<size_t>(j)];
        if (!(q <= limits_.q_max[static_cast<size_t>(j)] - limits_.hard_margin &&
              q >= limits_.q_min[static_cast<size_t>(j)] + limits_.hard_margin)) {
          return false;
        }
      }
      return true;
    case FaultCode::kStateInvalid:
      return std::all_of(s.q.begin(), s.q.end(), [](double x) { return std::isfinite(x); });
    // Fresh state is required of every clear; a driver fault is reset by the
    // HOLD the gate asks for after the clear; the gate's own stall and
    // output are gone once it runs again.
    case FaultCode::kStateStale:
    case FaultCode::kDriverFault:
    case FaultCode::kOutputInvalid:
    case FaultCode::kLoopStall:
    case FaultCode::kNone: return true;
  }
  return false;
}

// An operator's clear: only a fault at least 1 s old, with the state fresh,
// the arm at rest and the cause gone; it leads to HOLD (never straight to
// motion): only a command sent after the clear starts the arm again.
void Supervisor::HandleClear(const TickInput& in, bool state_fresh) {
  if (in.clear_serial == last_clear_serial_) return;
  last_clear_serial_ = in.clear_serial;
  const bool granted = state_ == GateState::kFault && in.now_us - state_since_us_ >= config_.clear_min_fault_age_us &&
                       state_fresh && AtRest(in.state.qd, config_.rest_speed) && CauseGone(in.state);
  if (!granted) {
    counters_.clears_refused++;
    return;
  }
  counters_.clears_granted++;
  fault_ = FaultCode::kNone;
  force_over_since_us_ = -1;
  hold_entered_serial_ = last_command_serial_;
  Enter(GateState::kHold, in.now_us);
}

Decision Supervisor::Tick(const TickInput& in) {
  const int64_t now = in.now_us;
  if (started_us_ < 0) {
    started_us_ = now;
    state_since_us_ = now;
  }
  Decision d;
  // The loop itself stalled (a compile on this host can stop even FIFO
  // threads for ~100 ms): the arm ran on the driver's watchdog meanwhile.
  if (last_tick_us_ >= 0 && now - last_tick_us_ > config_.loop_stall_us) Latch(FaultCode::kLoopStall, now);
  last_tick_us_ = now;

  const RobotStateInput& s = in.state;
  const int64_t state_age =
      s.valid ? now - s.received_us + std::max<int64_t>(0, s.age_at_receipt_us) : std::numeric_limits<int64_t>::max();
  const bool state_fresh = state_age <= config_.state_hold_us;
  if (state_fresh) {
    if (fresh_since_us_ < 0) fresh_since_us_ = now;
  } else if (s.valid) {
    if (fresh_since_us_ >= 0) counters_.state_gaps++;  // a gap begins
    fresh_since_us_ = -1;
  }
  if (s.valid && state_age > config_.state_fault_us) Latch(FaultCode::kStateStale, now);
  if (s.valid) {
    if (s.mode == DriverMode::kFault && last_driver_mode_ != DriverMode::kFault) Latch(FaultCode::kDriverFault, now);
    last_driver_mode_ = s.mode;
    WatchForce(s);
  }
  TakeCommand(in);
  HandleClear(in, state_fresh);

  if (state_ != GateState::kFault) {
    const bool usable = CommandFresh(now) && s.valid && s.mode != DriverMode::kFault;
    if (state_ == GateState::kHold) {
      if (usable && accepted_.serial > hold_entered_serial_) {
        Enter(GateState::kOk, now);
      }
    } else if (usable != (state_ == GateState::kOk)) {
      Enter(usable ? GateState::kOk : GateState::kAgentStale, now);
    }
  }
  d.state = state_;
  d.fault = fault_;
  d.run_pipeline = s.valid;
  d.hold_last_output = s.valid && !state_fresh && state_ != GateState::kFault;
  d.agent_active = state_ == GateState::kOk;
  d.u_agent = accepted_.qd;
  // Only when the gate commands motion: in HOLD and FAULT its output runs
  // down to zero on its own; following the arm's lagging motion there would
  // keep commanding it (measured: a braking arm re-accelerated in cycles).
  d.reseed_motion = s.valid && state_fresh && s.mode != DriverMode::kVelocity &&
                    (state_ == GateState::kOk || state_ == GateState::kAgentStale);
  return d;
}

void Supervisor::ReportPipelineFault(PipelineFault fault, int64_t now_us) {
  switch (fault) {
    case PipelineFault::kNone: return;
    case PipelineFault::kNonFiniteState: Latch(FaultCode::kStateInvalid, now_us); return;
    case PipelineFault::kHardLimit: Latch(FaultCode::kHardLimit, now_us); return;
    case PipelineFault::kNonFiniteOutput: Latch(FaultCode::kOutputInvalid, now_us); return;
  }
}

DriverMode CommandMode(GateState state, const JointArray& output, double rest_speed) {
  const bool moving = !AtRest(output, rest_speed);
  if (state == GateState::kOk || state == GateState::kAgentStale || moving) return DriverMode::kVelocity;
  return DriverMode::kHold;
}

}  // namespace ddpgfd::safety
