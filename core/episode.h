#pragma once

#include <vector>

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

}  // namespace ddpgfd::core
