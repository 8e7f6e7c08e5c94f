#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "common/bus/bus.h"

namespace ddpgfd::robot_tools {

struct SceneToolOptions {
  std::string key_file;                          // operator key (signs), actor key (checks reset requests)
  std::array<double, 7> pose{0, 0, 0, 1, 0, 0, 0};  // socket x y z (m, base frame) qw qx qy qz
  int32_t operator_id = 1;
  double rate_hz = 5.0;
  // Reset requests: answered by asking the operator on the terminal (place
  // the socket, type its pose or press Enter), or with accept_resets at once
  // with the pose unchanged (a fixture that is not moved between episodes).
  bool accept_resets = false;
  double seconds = 0.0;  // stop after this long (0: on SIGINT / SIGTERM)
};

// x y z qw qx qy qz checked (finite, within 3 m of the base, a non-zero
// quaternion) and the quaternion normalised; throws StartupError naming `what`.
std::array<double, 7> CheckedScenePose(std::array<double, 7> pose, const std::string& what);

// `ddpgfd scene`: a real cell's calibration tool. Publishes the socket pose
// on SCENE_STATE (source CALIBRATION, signed with the operator key) at
// rate_hz, and answers robot actors' SCENE_RESET requests (actor key): the
// answer carries the request's reset_id, so the actor starts its episode
// only after the operator has placed the socket. Returns the number of
// resets answered. Throws StartupError for a bad pose or key file.
int64_t RunSceneTool(bus::Bus& bus, const SceneToolOptions& options);

}  // namespace ddpgfd::robot_tools
