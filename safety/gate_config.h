#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/config/config_registry.h"
#include "safety/gate_supervisor.h"
#include "safety/limits.h"
#include "safety/pipeline.h"

namespace ddpgfd::safety {

// The `safety.*` keys of ddpgfd-safety (docs/SAFETY.md lists them with
// their reasons): values as a person writes them (ms, lists), turned into
// the pipeline's and supervisor's tables by the methods below once
// ValidateGateConfig has passed.
struct GateConfig {
  std::string key_file;                   // the robot bus's key file (mode 0600)
  int32_t id = 1;                         // this gate's source id
  std::vector<int32_t> driver_ids{1};     // robot state accepted from these (driver key)
  std::vector<int32_t> actor_ids{1};      // agent commands accepted from these (actor key)
  std::vector<int32_t> operator_ids{};    // operator commands from these (operator key; empty: any id)
  int32_t rt_priority = 80;               // the 1 kHz loop's SCHED_FIFO priority (never 99)
  int32_t io_priority = 70;               // the I/O threads' (they must not starve behind builds either)
  bool require_realtime = false;          // refuse to run when SCHED_FIFO or mlockall is refused
  double status_hz = 10.0;
  // Limits.
  double velocity_fraction = 0.5;         // of the URDF's joint velocities
  double acceleration = 10.0;             // rad/s^2, every joint
  double jerk = 5000.0;                   // rad/s^3, every joint
  ForceTermConfig force;
  std::vector<double> box_min{0.20, -0.60, -0.10}, box_max{1.00, 0.60, 0.70}, tool_offset{0.0, 0.0, 0.0};
  double speed_cap = 0.25;
  double box_margin = 0.005;
  // Watchdogs and guards (ms), thresholds.
  double agent_silence_ms = 300, agent_max_age_ms = 450;
  double state_hold_ms = 3, state_fault_ms = 10, loop_stall_ms = 10;
  double force_time_ms = 5, max_force_n = 30;
  std::vector<double> max_tau_ext{40.0, 40.0, 20.0, 20.0, 4.5, 4.5, 4.5};
  double start_guard_ms = 250, fresh_state_before_commands_ms = 100, clear_min_fault_age_ms = 1000;
  double rest_speed = 0.01;

  JointLimits Limits() const;
  CartesianLimits Cartesian() const;
  SupervisorConfig Supervisor() const;
};

void RegisterGateConfig(ConfigRegistry& registry, GateConfig& config);
// Throws StartupError naming the key of the first inconsistent value.
void ValidateGateConfig(const GateConfig& config);

}  // namespace ddpgfd::safety
