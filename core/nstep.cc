#include "core/nstep.h"

#include <stdexcept>

namespace ddpgfd::core {

std::vector<Transition> BuildTransitions(const Episode& episode, int n, float gamma, bool is_demo,
                                                 int64_t policy_version) {
  if (n < 1) throw std::invalid_argument("n-step: n must be >= 1");
  const int T = static_cast<int>(episode.steps.size());
  auto state_at = [&](int t) -> const std::vector<float>& {
    return t < T ? episode.steps[static_cast<size_t>(t)].s : episode.final_obs;
  };
  std::vector<Transition> out;
  out.reserve(static_cast<size_t>(T));
  for (int t = 0; t < T; ++t) {
    const auto& step = episode.steps[static_cast<size_t>(t)];
    Transition tr;
    tr.s = step.s;
    tr.a = step.a;
    tr.r = step.r;
    tr.s_next = state_at(t + 1);
    tr.done = episode.terminated && t == T - 1;
    const int k = std::min(n, T - t);
    float ret = 0.0f, discount = 1.0f;
    for (int i = 0; i < k; ++i) {
      ret += discount * episode.steps[static_cast<size_t>(t) + static_cast<size_t>(i)].r;  // sum_i gamma^i r_{t+i}
      discount *= gamma;
    }
    tr.n = k;
    tr.n_step_return = ret;
    tr.gamma_n = discount;  // gamma^k
    tr.s_n = state_at(t + k);
    tr.n_step_done = episode.terminated && t + k == T;
    tr.n_step = n;
    tr.gamma = gamma;
    tr.is_demo = is_demo;
    tr.policy_version = policy_version;
    tr.episode_step = t;
    out.push_back(std::move(tr));
  }
  return out;
}

}  // namespace ddpgfd::core
