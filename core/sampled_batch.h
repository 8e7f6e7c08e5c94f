#pragma once

#include <cstdint>
#include <vector>

#include "core/transition.h"

namespace ddpgfd::core {

// Address of a replay item: a priority update for a slot that has since been
// overwritten (another generation) is ignored.
struct ReplayKey {
  int64_t slot = -1;
  int64_t generation = -1;
  bool operator==(const ReplayKey&) const = default;
};

// A prioritized minibatch: the items, their keys (for the new priorities)
// and P(i); batch.weight holds (N P(i))^-beta normalised by the largest.
struct SampledBatch {
  std::vector<ReplayKey> keys;
  std::vector<double> probabilities;
  TransitionBatch batch;
};

}  // namespace ddpgfd::core
