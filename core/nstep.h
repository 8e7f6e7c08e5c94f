#pragma once

#include <cstdint>
#include <vector>

#include "core/episode.h"
#include "core/transition.h"

namespace ddpgfd::core {

// Each step's transition with its 1-step and n-step fields:
//   1-step: (s_t, a_t, r_t, s_{t+1}), done = terminated and t is the last step.
//   n-step: k = min(n, T - t) rewards, R = sum_{i<k} gamma^i r_{t+i}, s_n = s_{t+k},
//           gamma_n = gamma^k, n_step_done = terminated and t + k = T.
// Every transition carries n_step = n and gamma, the values it was built with.
// A truncated episode never sets done: the targets bootstrap from the last state.
std::vector<Transition> BuildTransitions(const Episode& episode, int n, float gamma, bool is_demo,
                                                 int64_t policy_version);

}  // namespace ddpgfd::core
