#pragma once

#include <cstdint>
#include <string>

#include "learner/observation_normalizer.h"
#include "lcmtypes/ddpgfd_msgs/policy_weights_t.hpp"
#include "nn/mlp.h"

namespace ddpgfd::actor {

// What an actor acts with: the learner's observation normaliser and actor
// network, at one version.
struct Policy {
  learner::ObservationNormalizer normalizer;
  nn::Mlp actor;
  int64_t version = -1;  // -1: initial weights (no learner yet)

  // pi(normalise(obs)) for one observation; `ws` is the caller's scratch.
  void Act(const std::vector<float>& obs, std::vector<float>& action, nn::MlpWorkspace& ws) const;
};

// The actor network and normaliser as one policy_weights_t (layers in nn::Mlp
// order: W_l as outputs x inputs row-major, then b_l; hidden ReLU).
ddpgfd_msgs::policy_weights_t ToWeightsMessage(const nn::Mlp& actor, const learner::ObservationNormalizer& normalizer,
                                               int64_t version, int64_t learner_step);

// The policy back from a message. Returns "" or what is wrong (sizes that
// disagree, an unknown activation, non-finite values); `expected_obs_dim` and
// `expected_act_dim` must match.
std::string FromWeightsMessage(const ddpgfd_msgs::policy_weights_t& m, int expected_obs_dim, int expected_act_dim,
                               Policy* out);

}  // namespace ddpgfd::actor
