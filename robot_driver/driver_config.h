#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/config/config_registry.h"
#include "robot_driver/driver_watchdog.h"
#include "robot_driver/mujoco_twin.h"

namespace ddpgfd::robot_driver {

enum class BackendKind : uint8_t { kMujocoTwin, kVendor };
const std::vector<std::pair<std::string_view, BackendKind>>& BackendNames();  // mujoco_twin | vendor

// The `driver.*` and `twin.*` keys of ddpgfd-driver (robot_driver/README.md).
struct DriverConfig {
  BackendKind backend = BackendKind::kMujocoTwin;
  std::string vendor_address;          // the vendor backend's arm (hostname / IP)
  std::string key_file;                // the robot bus's key file (mode 0600): "driver" signs, "safety" is checked
  std::vector<int32_t> safety_ids{1};  // ROBOT_COMMAND accepted from these source ids (safety key)
  int32_t id = 1;                      // this driver's source id on ROBOT_STATE
  int32_t rt_priority = 80;            // the 1 kHz loop's SCHED_FIFO priority
  int32_t io_priority = 70;            // the bus and publisher threads' (inherited from the main thread)
  bool require_realtime = false;       // exit 2 when SCHED_FIFO or mlockall is refused
  // Watchdog.
  // 3.5 ms, not 5: the driver sees a silence up to one tick (1 ms) late and
  // the arm answers the hold one tick after that, so 3.5 ms keeps braking
  // within 6 ms of the gate's last command -- measured from the twin's state
  // stream (safety_twin_test.GateKilled...): with 5 ms it began 6.5-7.2 ms
  // after the gate was killed.
  double hold_after_ms = 3.5;
  double fault_after_ms = 20.0;
  double a_max = 10.0;        // rad/s^2, every joint; holds decelerate at 2 a_max
  double rest_speed = 0.01;   // rad/s
  double stop_timeout_s = 2.0;  // at shutdown, hold this long at most for the arm to come to rest
  double stats_every_s = 10.0;
  TwinConfig twin;

  void Validate() const;  // throws StartupError naming the key
  WatchdogConfig Watchdog() const;
};

void RegisterDriverConfig(ConfigRegistry& registry, DriverConfig& config);

}  // namespace ddpgfd::robot_driver
