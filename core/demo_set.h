#pragma once

#include <string>
#include <vector>

#include "core/episode.h"

namespace ddpgfd::core {

// A set of demonstrations: recorded by the scripted demonstrator
// (demo_recorder.h) or read from a log (demo_log.h).
struct DemoSet {
  std::string task;
  std::vector<Episode> episodes;  // r = the sparse reward, shaped alongside
  int attempts = 0;                      // episodes the demonstrator ran (failures are discarded)
};

}  // namespace ddpgfd::core
