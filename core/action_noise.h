#pragma once

#include <random>
#include <vector>

namespace ddpgfd::core {

// The exploration noise a training actor adds to the policy's action, per
// action component (each kept in [-1, 1] afterwards):
//
//   n_1 = sigma * xi_1,   n_t = rho * n_{t-1} + sqrt(1 - rho^2) * sigma * xi_t,   xi_t ~ N(0, 1)
//
// a first-order autoregressive process (an Ornstein-Uhlenbeck process sampled
// once a control step), so every step's noise is N(0, sigma^2), as the
// paper's Gaussian noise is, and Corr(n_t, n_{t+k}) = rho^k. rho = 0 is the
// paper's white noise, drawn bit for bit as before (one N(0, sigma) draw a
// component a step from the caller's generator). rho > 0 is not the paper's:
// a run of steps pushing the same way, where white noise averages out within
// a step or two (docs/RESULTS.md "Probe: time-correlated action noise").
// Reset at every episode's start: the process starts from its stationary law.
class ActionNoise {
 public:
  // sigma in [0, 10], rho in [0, 1); the callers validate and name the flag.
  ActionNoise(double sigma, double rho);

  void Reset() { started_ = false; }
  // Adds this step's noise to `action` and clamps each component to [-1, 1].
  void Perturb(std::vector<float>& action, std::mt19937_64& rng);

 private:
  std::normal_distribution<float> draw_;
  float rho_, innovation_;  // rho and sqrt(1 - rho^2)
  bool started_ = false;
  std::vector<float> state_;  // n_{t-1}, unclamped
};

}  // namespace ddpgfd::core
