#pragma once

#include <cstdint>
#include <vector>

#include "nn/mlp.h"

namespace ddpgfd::replay {

// One transition in native form: the 1-step and n-step fields of
// lcmtypes/transition_t.lcm (see there for each field's meaning).
struct Transition {
  std::vector<float> s, a, s_next, s_n;
  float r = 0.0f;
  bool done = false;          // s_next terminal (goal reached); truncation is not done
  int32_t n = 1;              // rewards summed in n_step_return
  float n_step_return = 0.0f; // sum_{i<n} gamma^i r_{t+i}
  float gamma_n = 1.0f;       // gamma^n
  bool n_step_done = false;   // the n-step window ended in a terminal state
  bool is_demo = false;
  int64_t policy_version = -1;
  int64_t episode_step = 0;
};

// A minibatch as the learner consumes it: one column per transition.
struct TransitionBatch {
  nn::Matrix s, a, s_next, s_n;                // obs_dim (act_dim for a) x B
  nn::Vector r, n_step_return, gamma_n;        // B
  nn::Vector done, n_step_done, is_demo;       // B, 1.0f or 0.0f
  nn::Vector weight;                           // importance-sampling weight, B

  int size() const { return static_cast<int>(r.size()); }
  void Resize(int obs_dim, int act_dim, int batch);
  // Column i from a Transition (weight 1).
  void Set(int i, const Transition& t);
};

}  // namespace ddpgfd::replay
