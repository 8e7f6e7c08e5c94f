#pragma once

#include <cstdint>
#include <vector>

#include "core/observation_normalizer.h"
#include "nn/mlp.h"

namespace ddpgfd::core {

// What an actor acts with: the learner's observation normaliser and actor
// network, at one version.
struct Policy {
  ObservationNormalizer normalizer;
  nn::Mlp actor;
  int64_t version = -1;  // -1: initial weights (no learner yet)

  // pi(normalise(obs)) for one observation; `ws` is the caller's scratch.
  void Act(const std::vector<float>& obs, std::vector<float>& action, nn::MlpWorkspace& ws) const;
};

}  // namespace ddpgfd::core
