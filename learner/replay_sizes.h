#pragma once

#include <cstdint>
#include <optional>

#include "common/bus/bus.h"

namespace ddpgfd::learner {

struct ReplaySizes {
  int32_t obs_dim = 0;
  int32_t act_dim = 0;
};

// Asks the replay server which observation and action sizes it holds (a
// sample request with num_batches = 0), every 500 ms until it answers, for
// at most timeout_s. nullopt when no server answered in time or a
// termination signal came (`stopped` is then true). The learner needs no
// simulator to learn its network sizes.
std::optional<ReplaySizes> AskReplayForSizes(bus::Bus& bus, int32_t learner_id, double timeout_s, bool* stopped);

}  // namespace ddpgfd::learner
