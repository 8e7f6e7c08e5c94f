#include "core/action_noise.h"

#include <algorithm>
#include <cmath>

namespace ddpgfd::core {

ActionNoise::ActionNoise(double sigma, double rho)
    : draw_(0.0f, static_cast<float>(sigma)),
      rho_(static_cast<float>(rho)),
      innovation_(static_cast<float>(std::sqrt(1.0 - rho * rho))) {}

void ActionNoise::Perturb(std::vector<float>& action, std::mt19937_64& rng) {
  if (!started_) state_.assign(action.size(), 0.0f);
  for (size_t i = 0; i < action.size(); ++i) {
    const float xi = draw_(rng);  // N(0, sigma^2)
    // The first step draws from the stationary law; at rho = 0 every step is
    // 0 * n + 1 * xi = xi exactly, the white noise the trainers drew before.
    state_[i] = started_ ? rho_ * state_[i] + innovation_ * xi : xi;
    action[i] = std::clamp(action[i] + state_[i], -1.0f, 1.0f);
  }
  started_ = true;
}

}  // namespace ddpgfd::core
