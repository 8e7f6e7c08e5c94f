#include "nn/adam.h"

#include "nn/isa_kernels.h"

#include <cmath>
#include <stdexcept>

namespace ddpgfd::nn {

Adam::Adam(int64_t num_params, AdamConfig config) : config_(config) {
  m_.setZero(num_params);
  v_.setZero(num_params);
}

void Adam::Step(Vector& params, const Vector& grads) {
  if (grads.size() != m_.size() || params.size() != m_.size()) throw std::invalid_argument("Adam: size mismatch");
  ++t_;
  const auto t = static_cast<double>(t_);
  const auto c1 = static_cast<float>(1.0 - std::pow(static_cast<double>(config_.beta1), t));  // bias corrections
  const auto c2 = static_cast<float>(1.0 - std::pow(static_cast<double>(config_.beta2), t));
  // m = b1 m + (1 - b1) g; v = b2 v + (1 - b2) g^2; params -= lr (m / c1) / (sqrt(v / c2) + eps)
  Kernels().adam(params.data(), grads.data(), m_.data(), v_.data(), m_.size(), config_.learning_rate, config_.beta1,
                 config_.beta2, config_.epsilon, c1, c2);
}

}  // namespace ddpgfd::nn
