#pragma once

#include <cstdint>
#include <string>

#include "actor/robot_environment.h"
#include "common/bus/bus.h"
#include "core/demo_set.h"

namespace ddpgfd::robot_tools {

struct RobotDemoOptions {
  std::string task = "peg";
  int count = 10;                  // successful demonstrations to record
  uint64_t seed = 1;               // episode seeds (start pose, the twin's socket) and the demonstrator's imperfections
  int32_t actor_id = 1;            // the source id the gate takes commands from (safety.actor_ids, default [1])
  actor::RobotEnvironmentConfig robot;
};

// `ddpgfd demos --robot`: demonstrations recorded on the arm (the twin, or a
// real one) the way a teleoperator records them -- the scripted
// demonstrator drives the arm through the safety gate (a robot actor's
// episodes: reset through the gate, scene reset, one command per control
// period), and the episodes that reach the goal are kept. Gives up with a
// StartupError after 3 * count episodes.
core::DemoSet RecordRobotDemos(bus::Bus& bus, const RobotDemoOptions& options);

}  // namespace ddpgfd::robot_tools
