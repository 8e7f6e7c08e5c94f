#pragma once

#include "common/status.h"
#include "core/episode.h"
#include "lcmtypes/ddpgfd_msgs/transition_batch_t.hpp"

namespace ddpgfd::msgs {

// One whole episode as one transition_batch_t: every step's transition with
// its 1-step and n-step fields (BuildTransitions), the shaped reward of each
// step alongside the reward that trains.
ddpgfd_msgs::transition_batch_t EpisodeToBatch(const core::Episode& episode, int n, float gamma, bool is_demo,
                                               int64_t policy_version, int32_t actor_id, int64_t episode_id);

// The episode back from such a batch (steps s, a, r, shaped; the final state;
// whether it terminated), so that n-step fields can be rebuilt with another n
// or gamma. An error says what is wrong: sizes that disagree, steps out of
// order, non-finite numbers, a batch that is not one whole episode.
Status BatchToEpisode(const ddpgfd_msgs::transition_batch_t& batch, core::Episode* episode);

}  // namespace ddpgfd::msgs
