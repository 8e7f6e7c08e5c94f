#pragma once

#include <cstdint>

#include "robot_driver/robot_backend.h"

namespace ddpgfd::robot_driver {

// The driver's mode, as robot_state_t.mode reports it (same numbers as its
// MODE_* constants; driver_watchdog_test checks that they agree).
enum class DriverMode : int8_t { kIdle = 0, kVelocity = 1, kHold = 2, kFault = 3 };
const char* ToString(DriverMode mode);

// What a command asks for, from robot_command_t.mode: MODE_VELOCITY applies
// its qd; MODE_HOLD (and any other value, which no gate sends) stops and holds.
DriverMode CommandModeFromWire(int8_t wire_mode);

// The driver's own watchdog and the mode protocol with the gate
// (robot_driver/README.md), as one pure function of one tick: no clock, no
// I/O, no allocation, so the loop calls it and the tests derive its output
// by hand.
struct WatchdogConfig {
  int64_t hold_after_ns = 5'000'000;    // no accepted command this long: HOLD
  int64_t fault_after_ns = 20'000'000;  // this long: FAULT (latched)
  // Joint acceleration limit (rad/s^2); holds and faults decelerate at twice
  // it, libfranka's and UR's stop being in that range (facts/realtime.md).
  JointArray a_max{10, 10, 10, 10, 10, 10, 10};
  double rest_speed = 0.01;  // rad/s: every joint below it is at rest
  double tick_s = 0.001;     // one loop period: the ramp's step is 2 a_max tick_s
};

struct WatchdogInput {
  DriverMode mode = DriverMode::kHold;  // after the previous tick
  JointArray applied{};                 // the velocity applied at the previous tick
  JointArray measured_qd{};             // the arm's joint velocities now
  bool has_command = false;             // a command was ever accepted
  int64_t command_age_ns = 0;           // since the newest accepted command was received
  DriverMode command_mode = DriverMode::kHold;  // its CommandModeFromWire
  JointArray command_qd{};
  bool backend_fault = false;  // the backend reports a fault of its own
  bool stopping = false;       // the driver is shutting down: hold, whatever is commanded
};

enum class FaultCause : uint8_t { kNone = 0, kCommandTimeout, kBackend };

struct WatchdogOutput {
  DriverMode mode = DriverMode::kHold;
  JointArray qd{};  // the velocity to apply this tick
  // Events of this tick, for the counters.
  FaultCause fault = FaultCause::kNone;  // set on the tick that enters FAULT
  bool fault_reset = false;              // FAULT -> HOLD on a HOLD command at rest
  bool silence_hold = false;             // VELOCITY -> HOLD because commands stopped
};

// One tick:
// - FAULT is latched: the output decelerates to zero and stays there, whatever
//   is commanded, until a fresh MODE_HOLD command arrives while the arm is at
//   rest (every measured |qd| < rest_speed, the ramp at zero) and the backend
//   has no fault: then HOLD.
// - Otherwise a backend fault, or a command older than fault_after_ns, enters FAULT.
// - A command older than hold_after_ns (or none ever, or shutting down): HOLD,
//   decelerating to zero. Before the first command there is no link whose
//   loss could be detected: the driver holds and does not fault.
// - A fresh MODE_VELOCITY command: VELOCITY, its qd applied as it is (the
//   gate limits it); a fresh MODE_HOLD command: HOLD, decelerating to zero.
WatchdogOutput StepWatchdog(const WatchdogConfig& config, const WatchdogInput& in);

// True when the tick would reset a fault if the backend had none: the loop
// then asks the backend to clear its own first (RobotBackend::ClearFault).
bool FaultResetRequested(const WatchdogConfig& config, const WatchdogInput& in);

// `v` moved towards zero by at most 2 a_max tick_s per joint (exactly zero once within a step).
JointArray RampToZero(const JointArray& v, const WatchdogConfig& config);

// Every |qd| below rest_speed (false when any is not finite).
bool AtRest(const JointArray& qd, double rest_speed);

}  // namespace ddpgfd::robot_driver
