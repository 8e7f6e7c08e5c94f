#pragma once

#include <cstdint>
#include <string>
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

// The policy of a policy file (`ddpgfd train`'s policy.nn: networks
// "normalizer" and "actor"), version 0, checked against the task's
// dimensions. Throws StartupError naming the file and what is wrong.
Policy LoadPolicyFile(const std::string& path, int obs_dim, int act_dim);

}  // namespace ddpgfd::core
