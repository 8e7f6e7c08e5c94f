// Exploration noise: white (the paper's) drawn exactly as the trainers drew
// it before; time-correlated with the per-step law unchanged and the lag-k
// correlation rho^k; each episode starts afresh; actions stay in [-1, 1].
#include "core/action_noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace ddpgfd::core {
namespace {

TEST(ActionNoise, WhiteNoiseIsTheOldDrawBitForBit) {
  // Before: for each component a = clamp(a + N(0, sigma)(rng), -1, 1).
  std::mt19937_64 mine(42), old(42);
  std::normal_distribution<float> draw(0.0f, 0.3f);
  ActionNoise noise(0.3, 0.0);
  for (int episode = 0; episode < 20; ++episode) {
    noise.Reset();
    for (int t = 0; t < 30; ++t) {
      std::vector<float> a{0.1f * static_cast<float>(t % 7) - 0.3f, 0.9f, -0.95f};
      std::vector<float> expected = a;
      for (auto& x : expected) x = std::clamp(x + draw(old), -1.0f, 1.0f);
      noise.Perturb(a, mine);
      ASSERT_EQ(a, expected) << "episode " << episode << " step " << t;
    }
  }
}

TEST(ActionNoise, FollowsTheAutoregressiveRecursion) {
  // n_1 = sigma xi_1, n_2 = rho n_1 + sqrt(1 - rho^2) sigma xi_2, ... with the
  // same N(0, 1) draws scaled by sigma, from a copy of the generator.
  const double sigma = 0.2, rho = 0.6;
  std::mt19937_64 rng(7), copy(7);
  std::normal_distribution<float> draw(0.0f, static_cast<float>(sigma));
  ActionNoise noise(sigma, rho);
  float n = 0.0f;
  for (int t = 0; t < 10; ++t) {
    std::vector<float> a{0.0f};
    noise.Perturb(a, rng);
    const float xi = draw(copy);
    n = t == 0 ? xi : 0.6f * n + 0.8f * xi;  // sqrt(1 - 0.36) = 0.8
    EXPECT_NEAR(a[0], n, 1e-6f) << "step " << t;
  }
}

TEST(ActionNoise, CorrelatedNoiseKeepsThePerStepLawAndCorrelatesAsRhoToTheLag) {
  // sigma 0.1 keeps the clamp at 10 sigma (no effect); 20,000 episodes of 30
  // steps: the standard error of a std is ~0.5%, of a correlation ~0.003.
  const double sigma = 0.1, rho = 0.8;
  const size_t episodes = 20000, steps = 30;
  std::mt19937_64 rng(3);
  ActionNoise noise(sigma, rho);
  std::vector<std::vector<double>> n(episodes, std::vector<double>(steps));
  for (size_t e = 0; e < episodes; ++e) {
    noise.Reset();
    for (size_t t = 0; t < steps; ++t) {
      std::vector<float> a{0.0f};
      noise.Perturb(a, rng);
      n[e][t] = a[0];
    }
  }
  auto moment = [&](size_t t, size_t u) {
    double s = 0;
    for (size_t e = 0; e < episodes; ++e) s += n[e][t] * n[e][u];
    return s / static_cast<double>(episodes);
  };
  for (size_t t : {0u, 1u, 14u, 29u}) EXPECT_NEAR(std::sqrt(moment(t, t)), sigma, 0.03 * sigma) << "step " << t;
  for (size_t lag : {1u, 2u, 5u}) {
    const double corr = moment(10, 10 + lag) / std::sqrt(moment(10, 10) * moment(10 + lag, 10 + lag));
    EXPECT_NEAR(corr, std::pow(rho, static_cast<double>(lag)), 0.02) << "lag " << lag;
  }
  // Reset: an episode's first step owes nothing to the last one's end.
  double s = 0;
  for (size_t e = 0; e + 1 < episodes; ++e) s += n[e][steps - 1] * n[e + 1][0];
  EXPECT_NEAR(s / static_cast<double>(episodes - 1) / (sigma * sigma), 0.0, 0.03);
}

TEST(ActionNoise, KeepsActionsInTheUnitBox) {
  std::mt19937_64 rng(1);
  ActionNoise noise(2.0, 0.9);  // most draws leave [-1, 1] before the clamp
  int at_bound = 0;
  for (int t = 0; t < 1000; ++t) {
    std::vector<float> a{0.5f, -0.5f};
    noise.Perturb(a, rng);
    for (float x : a) {
      ASSERT_GE(x, -1.0f);
      ASSERT_LE(x, 1.0f);
      at_bound += (x == 1.0f || x == -1.0f);
    }
  }
  EXPECT_GT(at_bound, 500);  // P(|0.5 + N(0, 4)| > 1) is about 0.6 a component
}

}  // namespace
}  // namespace ddpgfd::core
