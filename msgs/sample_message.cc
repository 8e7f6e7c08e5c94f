#include "msgs/sample_message.h"

#include <cmath>
#include <string>

#include "msgs/transition_message.h"

namespace ddpgfd::msgs {

void AppendSampleItems(const core::SampledBatch& sample, ddpgfd_msgs::sample_response_t& response,
                       core::Transition& scratch) {
  const size_t first = response.items.size();
  response.items.resize(first + sample.keys.size());
  for (size_t i = 0; i < sample.keys.size(); ++i) {
    ddpgfd_msgs::sample_item_t& item = response.items[first + i];
    item.key.slot = sample.keys[i].slot;
    item.key.generation = sample.keys[i].generation;
    item.probability = sample.probabilities[i];
    item.is_weight = sample.batch.weight[static_cast<Eigen::Index>(i)];
    sample.batch.Get(static_cast<int>(i), &scratch);
    item.transition = TransitionToMessage(scratch, 0.0f);
  }
}

Status SampleItemsToBatch(const ddpgfd_msgs::sample_response_t& response, int first, int count, int obs_dim,
                          int act_dim, core::SampledBatch* out, core::Transition& scratch) {
  if (first < 0 || count < 1 || static_cast<size_t>(first) + static_cast<size_t>(count) > response.items.size()) {
    return Status::Invalid("items [" + std::to_string(first) + ", " + std::to_string(first + count) +
                           ") are not in the response");
  }
  out->batch.Resize(obs_dim, act_dim, count);
  out->keys.resize(static_cast<size_t>(count));
  out->probabilities.resize(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const auto& item = response.items[static_cast<size_t>(first) + static_cast<size_t>(i)];
    if (!std::isfinite(item.is_weight) || !(item.is_weight >= 0.0f) || !std::isfinite(item.probability)) {
      return Status::Invalid("item " + std::to_string(first + i) + ": a weight or probability that is not finite");
    }
    if (Status s = TransitionFromMessage(item.transition, obs_dim, act_dim, &scratch); !s.ok()) {
      return s.WithContext("item " + std::to_string(first + i) + ": ");
    }
    out->batch.Set(i, scratch);
    out->batch.weight[i] = item.is_weight;
    out->keys[static_cast<size_t>(i)] = {item.key.slot, item.key.generation};
    out->probabilities[static_cast<size_t>(i)] = item.probability;
  }
  return Status::Ok();
}

}  // namespace ddpgfd::msgs
