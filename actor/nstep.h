#pragma once

#include <cstdint>
#include <vector>

#include "replay_server/transition.h"

namespace ddpgfd::actor {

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

// Each step's transition with its 1-step and n-step fields:
//   1-step: (s_t, a_t, r_t, s_{t+1}), done = terminated and t is the last step.
//   n-step: k = min(n, T - t) rewards, R = sum_{i<k} gamma^i r_{t+i}, s_n = s_{t+k},
//           gamma_n = gamma^k, n_step_done = terminated and t + k = T.
// A truncated episode never sets done: the targets bootstrap from the last state.
std::vector<replay::Transition> BuildTransitions(const Episode& episode, int n, float gamma, bool is_demo,
                                                 int64_t policy_version);

}  // namespace ddpgfd::actor
