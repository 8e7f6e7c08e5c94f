#pragma once

#include <cstdint>
#include <string>

#include "common/bus/bus.h"

namespace ddpgfd::robot_tools {

struct DemoOptions {
  std::string key_file;     // the actor's key (and the safety and driver keys, to trust what it reads)
  std::string task = "peg";
  uint64_t seed = 1;        // the scene's: the same as the twin's twin.seed (the socket pose)
  int32_t actor_id = 1;     // must be in the gate's safety.actor_ids
  double rate_hz = 6.0;     // the agent's rate (the paper's arm acts at ~5-6 Hz)
  int max_steps = 90;
  double start_timeout_s = 10.0;
};

struct DemoResult {
  bool success = false;
  int steps = 0;            // commands sent
  double goal_distance = 0; // sum_i W_g |g_i - x_i| at the end (m)
  double rate_hz = 0;       // measured command rate
  std::string reason;       // why it stopped
};

// `ddpgfd robot-demo`: the scripted demonstrator as a robot actor. It reads
// the arm's ROBOT_STATE, makes the task's observation from it (the socket
// pose from the scene's seed: on a real cell it comes from calibration),
// and sends the demonstrator's joint velocities as actor-signed
// AGENT_COMMAND for the running gate's session at rate_hz, until the task's
// success test holds or max_steps. Then it stops sending: the gate brings
// the arm to rest.
DemoResult RunRobotDemo(bus::Bus& bus, const DemoOptions& options);

}  // namespace ddpgfd::robot_tools
