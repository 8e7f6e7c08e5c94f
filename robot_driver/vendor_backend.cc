#include "robot_driver/vendor_backend.h"

#include "common/error.h"

namespace ddpgfd::robot_driver {

void VendorBackend::Open() {
  // With an SDK this would, in order:
  //  1. connect:          e.g. franka::Robot robot(address_, franka::RealtimeConfig::kEnforce),
  //                       ur_rtde::RTDEControlInterface(address_), or an Intera client;
  //  2. check the arm:    model and joint count (7), firmware version, no active error
  //                       (franka::Robot::readOnce().current_errors; UR safety status);
  //  3. set its limits:   collision / torque thresholds, its own command watchdog
  //                       (libfranka: setCollisionBehavior; RTDE: the watchdog register);
  //  4. enter joint-velocity control with zero velocity (libfranka: control() with a
  //                       JointVelocities callback -- its 1 kHz loop then calls us;
  //                       RTDE: speedJ(0) at 500 Hz; Intera: velocity mode at 100-800 Hz);
  //  5. set connected_ = true.
  // No SDK is compiled into this build, so there is nothing to connect to.
  throw StartupError("driver.backend vendor (" + address_ +
                     "): no vendor SDK compiled in (robot_driver/README.md says how to add one); "
                     "use driver.backend mujoco_twin");
}

bool VendorBackend::Read(int64_t /*now_ns*/, RobotReading* out) {
  // SDK: the newest robot state of this cycle (libfranka: the RobotState passed to the
  // control callback -- q, dq, tau_J, tau_ext_hat_filtered, O_F_ext_hat_K rotated into
  // the base frame; RTDE: getActualQ / getActualQd / getJointTorques /
  // getActualTCPForce). A state older than one cycle, or a link the SDK reports down,
  // returns false; an arm reflex or error (current_errors, a protective stop) sets
  // out->fault.
  if (!connected_) return false;
  *out = RobotReading{};
  out->fault = true;
  return false;
}

void VendorBackend::Write(const JointArray& /*qd*/) {
  // SDK: the joint velocities for the next cycle (libfranka: return
  // franka::JointVelocities(qd) from the callback, with franka::limitRate on as a second
  // guard; RTDE: speedJ(qd, acceleration, dt); Intera: a JointCommand in VELOCITY_MODE).
  // Must not block longer than the device's cycle.
}

bool VendorBackend::ClearFault() {
  // SDK: acknowledge the arm's error once the driver's reset conditions hold (libfranka:
  // automaticErrorRecovery(), which moves the arm and blocks -- run it on a worker thread
  // and report "cleared" here when it has finished; RTDE: unlockProtectiveStop()).
  return false;
}

void VendorBackend::Close() {
  // SDK: command zero velocity, let the arm stop under its own limits, engage the brakes
  // or position hold (libfranka: stop(); RTDE: speedStop(10.0), stopScript()), disconnect.
  connected_ = false;
}

std::string VendorBackend::Summary() const { return "vendor backend (no SDK compiled in)"; }

}  // namespace ddpgfd::robot_driver
