#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace ddpgfd::robot_driver {

constexpr int kJoints = 7;
using JointArray = std::array<double, kJoints>;
using Wrench = std::array<double, 6>;  // force (N, xyz) then torque (N m, xyz)

// One measurement of the arm, as robot_state_t reports it (units there).
struct RobotReading {
  JointArray q{}, qd{}, tau{}, tau_ext{};
  Wrench f_ext{};  // at the flange, base frame
  // The arm (or twin) reports a fault of its own: a reflex, a lost link,
  // a brake engaged, a simulation gone non-finite. The driver latches FAULT.
  bool fault = false;
};

// What the driver needs from an arm (DESIGN.md "robot driver"): the MuJoCo
// twin (mujoco_twin.h) and real arms through their vendor's SDK
// (vendor_backend.h) implement it, so the loop, the watchdog and the bus are
// the same for both.
//
// Threads: Open() and Close() run at start-up and shutdown; Read(), Write()
// and ClearFault() run on the 1 kHz loop and must not allocate, lock, log or
// block beyond the device's own cycle (a vendor call that can block, such
// as an error-recovery motion, belongs on another thread with its result
// handed over). Summary() is called from the logging thread.
class RobotBackend {
 public:
  virtual ~RobotBackend() = default;
  RobotBackend() = default;
  RobotBackend(const RobotBackend&) = delete;
  RobotBackend& operator=(const RobotBackend&) = delete;

  virtual std::string name() const = 0;

  // Connects to the arm (or builds the twin) and leaves it at rest, ready for
  // velocity commands. Throws StartupError naming the cause.
  virtual void Open() = 0;

  // Once per tick, first: the newest measurement at `now_ns` (CLOCK_MONOTONIC,
  // on the loop's 1 ms grid; the twin advances its physics to it, a real arm
  // ignores it). False when there is none (the link is down): the driver faults.
  virtual bool Read(int64_t now_ns, RobotReading* out) = 0;

  // Once per tick, after Read: the joint velocities (rad/s) to hold until the
  // next Write.
  virtual void Write(const JointArray& qd) = 0;

  // Clears the backend's own fault (RobotReading::fault) when the driver's
  // fault is being reset; true when it is clear now.
  virtual bool ClearFault() = 0;

  // Stops the arm (brakes / velocity zero) and disconnects. Idempotent.
  virtual void Close() = 0;

  // The backend's counters, one line for the driver's log.
  virtual std::string Summary() const = 0;

  // The task scene beside the arm, where the backend owns one: the twin
  // does (its socket); a real arm does not (on a real cell a calibration
  // tool publishes the scene, `ddpgfd scene`). Both calls are safe from any
  // thread: a reset request is handed to the loop, which re-places the
  // scene between two physics steps and hands back the result.
  struct ScenePose {
    std::array<double, 3> socket_pos{};
    std::array<double, 4> socket_quat{1, 0, 0, 0};  // w x y z
    int64_t reset_id = 0;                           // the request it answers (0: the opening scene)
    int64_t requester_session_id = 0;
  };
  virtual bool has_scene() const { return false; }
  virtual void RequestSceneReset(int64_t /*reset_id*/, int64_t /*requester_session_id*/, uint64_t /*seed*/) {}
  // False when the backend has no scene (or none yet).
  virtual bool Scene(ScenePose* /*out*/) { return false; }
};

}  // namespace ddpgfd::robot_driver
