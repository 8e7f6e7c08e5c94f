#include "msgs/episode_message.h"

#include <cmath>

#include "core/nstep.h"
#include "msgs/transition_message.h"

namespace ddpgfd::msgs {

ddpgfd_msgs::transition_batch_t EpisodeToBatch(const core::Episode& episode, int n, float gamma, bool is_demo,
                                               int64_t policy_version, int32_t actor_id, int64_t episode_id) {
  const auto transitions = core::BuildTransitions(episode, n, gamma, is_demo, policy_version);
  ddpgfd_msgs::transition_batch_t batch{};
  batch.actor_id = actor_id;
  batch.episode_id = episode_id;
  batch.first_step = 0;
  batch.num_transitions = static_cast<int32_t>(transitions.size());
  for (size_t i = 0; i < transitions.size(); ++i) {
    batch.transitions.push_back(TransitionToMessage(transitions[i], episode.steps[i].shaped));
  }
  return batch;
}

Status BatchToEpisode(const ddpgfd_msgs::transition_batch_t& batch, core::Episode* episode) {
  if (batch.num_transitions < 1 || static_cast<size_t>(batch.num_transitions) != batch.transitions.size()) {
    return Status::Invalid("an episode needs at least one transition");
  }
  if (batch.first_step != 0) {
    return Status::Invalid("batch does not start the episode (first_step " + std::to_string(batch.first_step) + ")");
  }
  core::Episode e;
  const auto& first = batch.transitions.front();
  for (size_t i = 0; i < batch.transitions.size(); ++i) {
    const auto& t = batch.transitions[i];
    const std::string at = "transition " + std::to_string(i) + ": ";
    if (t.obs_dim != first.obs_dim || t.act_dim != first.act_dim || t.obs_dim < 1 || t.act_dim < 1) {
      return Status::Invalid(at + "observation or action size differs within the episode");
    }
    if (t.episode_step != static_cast<int64_t>(i)) return Status::Invalid(at + "steps out of order");
    if (!AllFinite(t.s) || !AllFinite(t.a) || !AllFinite(t.s_next) || !std::isfinite(t.r) || !std::isfinite(t.shaped_r)) {
      return Status::Invalid(at + "non-finite value");
    }
    if (i > 0 && batch.transitions[i - 1].s_next != t.s) return Status::Invalid(at + "does not continue from the previous step");
    if (t.done && i + 1 != batch.transitions.size()) return Status::Invalid(at + "terminal before the episode's end");
    e.steps.push_back({t.s, t.a, t.r, t.shaped_r});
  }
  e.final_obs = batch.transitions.back().s_next;
  e.terminated = batch.transitions.back().done;
  *episode = std::move(e);
  return Status::Ok();
}

}  // namespace ddpgfd::msgs
