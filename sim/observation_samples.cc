#include "sim/observation_samples.h"

#include <random>

namespace ddpgfd::sim {

std::vector<std::vector<float>> RandomActionObservations(Environment& env) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<std::vector<float>> samples;
  std::vector<float> action(static_cast<size_t>(env.act_dim()));
  for (uint64_t e = 0; e < 20; ++e) {
    samples.push_back(env.Reset(2'000'000'000ull + e));
    for (int t = 0; t < env.max_steps(); ++t) {
      for (auto& a : action) a = u(rng);
      const auto r = env.Step(action);
      samples.push_back(r.obs);
      if (r.terminated || r.truncated) break;
    }
  }
  return samples;
}

}  // namespace ddpgfd::sim
