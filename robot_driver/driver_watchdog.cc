#include "robot_driver/driver_watchdog.h"

#include <algorithm>
#include <cmath>

namespace ddpgfd::robot_driver {

namespace {

// robot_state_t / robot_command_t MODE_* (the generated header is not
// included here: this file stays free of the transport).
constexpr int8_t kWireVelocity = 1;

bool AllZero(const JointArray& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return x == 0.0; });
}

bool AllFinite(const JointArray& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

bool Fresh(const WatchdogConfig& c, const WatchdogInput& in) {
  return in.has_command && in.command_age_ns < c.hold_after_ns;
}

}  // namespace

const char* ToString(DriverMode mode) {
  switch (mode) {
    case DriverMode::kIdle: return "IDLE";
    case DriverMode::kVelocity: return "VELOCITY";
    case DriverMode::kHold: return "HOLD";
    case DriverMode::kFault: return "FAULT";
  }
  return "?";
}

DriverMode CommandModeFromWire(int8_t wire_mode) {
  return wire_mode == kWireVelocity ? DriverMode::kVelocity : DriverMode::kHold;
}

JointArray RampToZero(const JointArray& v, const WatchdogConfig& c) {
  JointArray out{};
  for (size_t j = 0; j < v.size(); ++j) {
    // One tick's velocity change at 2 a_max; within a step (up to rounding:
    // 1.0 rad/s in steps of 0.02 must end after exactly 50 ticks) it is zero.
    const double step = 2.0 * c.a_max[j] * c.tick_s;
    const double x = std::isfinite(v[j]) ? v[j] : 0.0;
    out[j] = std::abs(x) <= step * (1.0 + 1e-9) ? 0.0 : x - std::copysign(step, x);
  }
  return out;
}

bool AtRest(const JointArray& qd, double rest_speed) {
  return std::all_of(qd.begin(), qd.end(), [rest_speed](double x) { return std::abs(x) < rest_speed; });
}

bool FaultResetRequested(const WatchdogConfig& c, const WatchdogInput& in) {
  return in.mode == DriverMode::kFault && Fresh(c, in) && in.command_mode == DriverMode::kHold &&
         AtRest(in.measured_qd, c.rest_speed) && AllZero(in.applied);
}

WatchdogOutput StepWatchdog(const WatchdogConfig& c, const WatchdogInput& in) {
  WatchdogOutput out;
  const JointArray stop = RampToZero(in.applied, c);
  if (in.mode == DriverMode::kFault) {
    out.qd = stop;
    if (FaultResetRequested(c, in) && !in.backend_fault) {
      out.mode = DriverMode::kHold;
      out.fault_reset = true;
    } else {
      out.mode = DriverMode::kFault;
    }
    return out;
  }
  if (in.backend_fault || (in.has_command && in.command_age_ns >= c.fault_after_ns)) {
    out.mode = DriverMode::kFault;
    out.qd = stop;
    out.fault = in.backend_fault ? FaultCause::kBackend : FaultCause::kCommandTimeout;
    return out;
  }
  const bool fresh = Fresh(c, in);
  if (fresh && !in.stopping && in.command_mode == DriverMode::kVelocity && AllFinite(in.command_qd)) {
    out.mode = DriverMode::kVelocity;
    out.qd = in.command_qd;
    return out;
  }
  out.mode = DriverMode::kHold;
  out.qd = stop;
  out.silence_hold = !fresh && in.mode == DriverMode::kVelocity;
  return out;
}

}  // namespace ddpgfd::robot_driver
