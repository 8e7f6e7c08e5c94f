#pragma once

#include <string>

namespace ddpgfd::testing {

// Absolute path of a built test helper (e.g. "bus_peer") in the build tree.
inline std::string HelperPath(const std::string& name) { return std::string(DDPGFD_BINARY_DIR) + "/tests/" + name; }

}  // namespace ddpgfd::testing
