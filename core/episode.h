#pragma once

#include <vector>

#include "core/reward_kind.h"

namespace ddpgfd::core {

// One finished episode as the actor saw it.
struct Episode {
  struct Step {
    std::vector<float> s, a;
    float r = 0.0f;       // the reward that trains
    float shaped = 0.0f;  // the shaped reward, kept whichever trains (reports, demonstration logs)
  };
  std::vector<Step> steps;
  std::vector<float> final_obs;  // the state after the last step
  bool terminated = false;       // goal reached (no bootstrap); false: truncated by the time limit
};

// A recorded episode (a demonstration: sparse rewards, ended at the goal) as a
// run training on `reward` sees it: under the shaped reward its rewards are
// the shaped ones and its goal is not terminal (sim::EndOfEpisode says why).
inline void UseTrainingReward(Episode& episode, RewardKind reward) {
  if (reward != RewardKind::kShaped) return;
  for (auto& step : episode.steps) step.r = step.shaped;
  episode.terminated = episode.terminated && EndsOnSuccess(reward);
}

}  // namespace ddpgfd::core
