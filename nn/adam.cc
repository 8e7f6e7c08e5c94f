#include "nn/adam.h"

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
  const float b1 = config_.beta1, b2 = config_.beta2;
  m_ = b1 * m_ + (1.0f - b1) * grads;                       // m_t = b1 m + (1 - b1) g
  v_ = b2 * v_ + (1.0f - b2) * grads.cwiseProduct(grads);   // v_t = b2 v + (1 - b2) g^2
  const double t = static_cast<double>(t_);
  const auto c1 = static_cast<float>(1.0 - std::pow(static_cast<double>(b1), t));  // bias corrections
  const auto c2 = static_cast<float>(1.0 - std::pow(static_cast<double>(b2), t));
  params.array() -= config_.learning_rate * (m_.array() / c1) / ((v_.array() / c2).sqrt() + config_.epsilon);
}

}  // namespace ddpgfd::nn
