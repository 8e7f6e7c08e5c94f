#pragma once

#include <cstdint>
#include <vector>

#include "nn/mlp.h"

namespace ddpgfd::core {

// The fields of one transition, listed once. Every conversion of a transition
// (to and from its message, into and out of a batch column, the replay's
// store) expands these lists, so a field added here reaches all of them; the
// names are those of lcmtypes/transition_t.lcm (see there for each meaning).
//   X(name): observation-sized vectors (obs_dim floats).
#define DDPGFD_TRANSITION_OBS_FIELDS(X) X(s) X(s_next) X(s_n)
//   X(name, type): scalars. `a` (act_dim floats) is the one other vector.
#define DDPGFD_TRANSITION_SCALAR_FIELDS(X)                                                          \
  X(r, float) X(done, bool) X(n, int32_t) X(n_step_return, float) X(gamma_n, float)                 \
  X(n_step_done, bool) X(is_demo, bool) X(n_step, int32_t) X(gamma, float) X(policy_version, int64_t) \
  X(episode_step, int64_t)

// One transition in native form: the 1-step and n-step fields of DDPGfD.
struct Transition {
  std::vector<float> s, a, s_next, s_n;
  float r = 0.0f;
  bool done = false;          // s_next terminal (goal reached); truncation is not done
  int32_t n = 1;              // rewards summed in n_step_return (< n_step near the episode end)
  float n_step_return = 0.0f; // sum_{i<n} gamma^i r_{t+i}
  float gamma_n = 1.0f;       // gamma^n
  bool n_step_done = false;   // the n-step window ended in a terminal state
  bool is_demo = false;
  int32_t n_step = 1;         // the n it was built with (the run's n-step horizon)
  float gamma = 1.0f;         // the discount it was built with
  int64_t policy_version = -1;
  int64_t episode_step = 0;
};

// How a batch holds a scalar column: the learner's math reads floats (a bool
// is 1.0f or 0.0f), counters and versions stay integers.
template <typename T>
struct BatchColumnOf {
  using type = std::vector<T>;
};
template <>
struct BatchColumnOf<float> {
  using type = nn::Vector;
};
template <>
struct BatchColumnOf<bool> {
  using type = nn::Vector;
};
template <typename T>
using BatchColumn = typename BatchColumnOf<T>::type;

// Transitions as columns: a minibatch as the learner consumes it, and the
// replay's store (one column per slot). Column-major, so each transition's
// observation is contiguous.
struct TransitionBatch {
  nn::Matrix s, s_next, s_n;  // obs_dim x B
  nn::Matrix a;               // act_dim x B
#define DDPGFD_DECLARE_COLUMN(name, type) BatchColumn<type> name;
  DDPGFD_TRANSITION_SCALAR_FIELDS(DDPGFD_DECLARE_COLUMN)
#undef DDPGFD_DECLARE_COLUMN
  nn::Vector weight;  // importance-sampling weight, B (1 unless sampled with weights)

  int size() const { return static_cast<int>(weight.size()); }
  int obs_dim() const { return static_cast<int>(s.rows()); }
  int act_dim() const { return static_cast<int>(a.rows()); }
  void Resize(int obs_dim, int act_dim, int batch);
  // Column i := t (weight 1). t's vectors must be obs_dim / act_dim long.
  void Set(int i, const Transition& t);
  // t := column i (reusing t's vectors' capacity).
  void Get(int i, Transition* t) const;
  // Column i := column j of `from` (same sizes); the weight is not copied.
  void CopyColumn(const TransitionBatch& from, int j, int i);
};

}  // namespace ddpgfd::core
