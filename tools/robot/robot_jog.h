#pragma once

#include <cstdint>
#include <string>

#include "common/bus/bus.h"

namespace ddpgfd::robot_tools {

struct JogOptions {
  std::string key_file;  // the actor's key (and the safety and driver keys)
  int32_t actor_id = 1;
  int joint = 6;         // 0..6
  double velocity = 0.2; // rad/s, as commanded (the gate limits it)
  double flip_s = 0.0;   // reverse the direction every flip_s seconds (0: never)
  double rate_hz = 6.0;
  double seconds = 0.0;  // 0: until SIGINT / SIGTERM
};

// `ddpgfd robot-jog`: moves one joint through the gate -- actor-signed
// AGENT_COMMAND for the running gate's session at rate_hz -- for checking a
// cell, and as the steady robot actor of bench/run safety. Returns the
// number of commands sent; throws StartupError when no gate answers.
int64_t JogJoint(bus::Bus& bus, const JogOptions& options);

}  // namespace ddpgfd::robot_tools
