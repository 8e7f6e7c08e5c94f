#pragma once

#include <cstdint>
#include <string>

#include "common/status.h"
#include "core/observation_normalizer.h"
#include "core/policy.h"
#include "lcmtypes/ddpgfd_msgs/policy_weights_t.hpp"
#include "nn/mlp.h"

namespace ddpgfd::msgs {

// The actor network and normaliser as one policy_weights_t (layers in nn::Mlp
// order: W_l as outputs x inputs row-major, then b_l; hidden ReLU).
ddpgfd_msgs::policy_weights_t ToWeightsMessage(const nn::Mlp& actor, const core::ObservationNormalizer& normalizer,
                                               int64_t version, int64_t learner_step);

// The policy back from a message. An error says what is wrong (sizes that
// disagree, an unknown activation, non-finite values); `expected_obs_dim` and
// `expected_act_dim` must match.
Status FromWeightsMessage(const ddpgfd_msgs::policy_weights_t& m, int expected_obs_dim, int expected_act_dim,
                          core::Policy* out);

}  // namespace ddpgfd::msgs
