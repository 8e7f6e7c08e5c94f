#pragma once

#include <vector>

#include "common/status.h"
#include "core/sampled_batch.h"
#include "lcmtypes/ddpgfd_msgs/sample_response_t.hpp"

namespace ddpgfd::msgs {

// Appends one sampled minibatch to a response's items (keys, P(i), weights
// and every transition field: sampled items carry their true n, gamma^n and
// policy version). `scratch` is reused between calls.
void AppendSampleItems(const core::SampledBatch& sample, ddpgfd_msgs::sample_response_t& response,
                       core::Transition& scratch);

// Items [first, first + count) of a response as a minibatch in `out`
// (observations as sent, not normalised; weights from the items) and their
// keys. An error when an item has other sizes, a non-finite value or a
// transition that fails TransitionFromMessage's checks.
Status SampleItemsToBatch(const ddpgfd_msgs::sample_response_t& response, int first, int count, int obs_dim,
                          int act_dim, core::SampledBatch* out, core::Transition& scratch);

}  // namespace ddpgfd::msgs
