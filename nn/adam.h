#pragma once

#include <cstdint>

#include "nn/mlp.h"

namespace ddpgfd::nn {

struct AdamConfig {
  float learning_rate = 1e-3f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float epsilon = 1e-8f;
};

// Adam with bias correction (Kingma & Ba, Algorithm 1) over a flat parameter vector.
class Adam {
 public:
  Adam() = default;
  Adam(int64_t num_params, AdamConfig config);

  // params -= lr * m_hat / (sqrt(v_hat) + eps), with m, v the moment estimates of grads.
  void Step(Vector& params, const Vector& grads);

  const AdamConfig& config() const { return config_; }
  int64_t steps() const { return t_; }
  Vector& m() { return m_; }
  Vector& v() { return v_; }
  void set_steps(int64_t t) { t_ = t; }

 private:
  AdamConfig config_;
  int64_t t_ = 0;
  Vector m_, v_;
};

}  // namespace ddpgfd::nn
