#include "robot_driver/driver_config.h"

#include <cmath>

#include "common/error.h"

namespace ddpgfd::robot_driver {

const std::vector<std::pair<std::string_view, BackendKind>>& BackendNames() {
  static const std::vector<std::pair<std::string_view, BackendKind>> names{{"mujoco_twin", BackendKind::kMujocoTwin},
                                                                            {"vendor", BackendKind::kVendor}};
  return names;
}

void DriverConfig::Validate() const {
  auto fail = [](const std::string& what) { throw StartupError(what); };
  if (key_file.empty()) fail("driver.key_file: not set (the robot bus is authenticated: roles driver and safety)");
  if (safety_ids.empty()) fail("driver.safety_ids: empty (no gate could command the arm)");
  if (rt_priority < 1 || rt_priority > 98) fail("driver.rt_priority: use 1..98 (99 outranks the kernel's threads)");
  if (io_priority < 1 || io_priority >= rt_priority) fail("driver.io_priority: use 1..rt_priority-1");
  if (!(hold_after_ms > 0.0)) fail("driver.hold_after_ms: must be > 0");
  if (!(fault_after_ms > hold_after_ms)) fail("driver.fault_after_ms: must be > driver.hold_after_ms");
  if (!(fault_after_ms <= 1000.0)) fail("driver.fault_after_ms: at most 1000");
  if (!(a_max > 0.0) || !std::isfinite(a_max)) fail("driver.a_max: must be > 0");
  if (!(rest_speed > 0.0) || !std::isfinite(rest_speed)) fail("driver.rest_speed: must be > 0");
  if (!(stop_timeout_s >= 0.0 && stop_timeout_s <= 60.0)) fail("driver.stop_timeout_s: use [0, 60]");
  if (!(stats_every_s > 0.0)) fail("driver.stats_every_s: must be > 0");
  if (backend == BackendKind::kMujocoTwin) twin.Validate();
}

WatchdogConfig DriverConfig::Watchdog() const {
  WatchdogConfig w;
  w.hold_after_ns = std::llround(hold_after_ms * 1e6);
  w.fault_after_ns = std::llround(fault_after_ms * 1e6);
  w.a_max.fill(a_max);
  w.rest_speed = rest_speed;
  return w;
}

void RegisterDriverConfig(ConfigRegistry& r, DriverConfig& c) {
  r.AddEnum("driver.backend", &c.backend, BackendNames(), "the arm: the MuJoCo twin, or a vendor SDK's");
  r.Add("driver.vendor_address", &c.vendor_address, "the vendor backend's arm (hostname or IP)");
  r.Add("driver.key_file", &c.key_file, "robot-bus key file (roles driver and safety used; mode 0600)");
  r.Add("driver.safety_ids", &c.safety_ids, "source ids whose ROBOT_COMMAND is taken (safety key)");
  r.Add("driver.id", &c.id, "this driver's source id on ROBOT_STATE");
  r.Add("driver.rt_priority", &c.rt_priority, "SCHED_FIFO priority of the 1 kHz loop (1..98)");
  r.Add("driver.io_priority", &c.io_priority, "SCHED_FIFO priority of the bus and publisher threads (1..rt_priority-1)");
  r.Add("driver.require_realtime", &c.require_realtime, "exit 2 when SCHED_FIFO or mlockall is refused");
  r.Add("driver.hold_after_ms", &c.hold_after_ms, "no accepted command this long: HOLD (decelerate to rest)");
  r.Add("driver.fault_after_ms", &c.fault_after_ms, "no accepted command this long: FAULT (latched)");
  r.Add("driver.a_max", &c.a_max, "joint acceleration limit (rad/s^2); holds and faults decelerate at twice it");
  r.Add("driver.rest_speed", &c.rest_speed, "every joint below this is at rest (rad/s)");
  r.Add("driver.stop_timeout_s", &c.stop_timeout_s, "at shutdown, hold at most this long for the arm to come to rest");
  r.Add("driver.stats_every_s", &c.stats_every_s, "seconds between counter lines in the log");
  r.Add("twin.task", &c.twin.task, "the twin's task scene (peg | drive | clip | cable)");
  r.Add("twin.seed", &c.twin.seed, "seed of the twin's reset (home-pose noise, socket placement)");
  r.Add("twin.models_dir", &c.twin.models_dir, "MJCF directory (empty: the installed or source models)");
  r.Add("twin.max_catchup_steps", &c.twin.max_catchup_steps, "physics steps at most per tick when behind wall time");
  r.Add("twin.resync_after_s", &c.twin.resync_after_s, "further behind wall time than this: drop the backlog");
  r.Add("twin.push_at_s", &c.twin.push_at_s, "test hook: push the plug this long after start (s; 0: never)");
  r.Add("twin.push_force", &c.twin.push_force, "the push: force on the plug, world x y z (N)");
  r.Add("twin.push_duration_s", &c.twin.push_duration_s, "how long the push lasts (s)");
}

}  // namespace ddpgfd::robot_driver
