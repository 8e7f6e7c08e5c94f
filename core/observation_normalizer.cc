#include "core/observation_normalizer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ddpgfd::core {

ObservationNormalizer ObservationNormalizer::FromSamples(const std::vector<std::vector<float>>& observations) {
  if (observations.empty()) throw std::invalid_argument("ObservationNormalizer: no observations");
  const size_t dim = observations.front().size();
  std::vector<double> sum(dim, 0.0), sum2(dim, 0.0);
  for (const auto& o : observations) {
    if (o.size() != dim) throw std::invalid_argument("ObservationNormalizer: observations differ in size");
    for (size_t i = 0; i < dim; ++i) {
      sum[i] += o[i];
      sum2[i] += static_cast<double>(o[i]) * o[i];
    }
  }
  ObservationNormalizer n;
  const auto count = static_cast<double>(observations.size());
  for (size_t i = 0; i < dim; ++i) {
    const double mean = sum[i] / count;
    const double var = std::max(0.0, sum2[i] / count - mean * mean);
    const double std = std::sqrt(var);
    n.mean_.push_back(static_cast<float>(mean));
    n.inv_std_.push_back(std > 1e-6 ? static_cast<float>(1.0 / std) : 1.0f);
  }
  return n;
}

ObservationNormalizer ObservationNormalizer::Identity(int dim) {
  ObservationNormalizer n;
  n.mean_.assign(static_cast<size_t>(dim), 0.0f);
  n.inv_std_.assign(static_cast<size_t>(dim), 1.0f);
  return n;
}

StatusOr<ObservationNormalizer> ObservationNormalizer::FromMeanInvStd(std::vector<float> mean,
                                                                      std::vector<float> inv_std) {
  if (mean.size() != inv_std.size()) return Status::Invalid("normalizer: mean and scale differ in size");
  for (size_t i = 0; i < mean.size(); ++i) {
    if (!std::isfinite(mean[i]) || !std::isfinite(inv_std[i]) || !(inv_std[i] > 0.0f)) {
      return Status::Invalid("normalizer: dimension " + std::to_string(i) + " is not finite with a positive scale");
    }
  }
  ObservationNormalizer n;
  n.mean_ = std::move(mean);
  n.inv_std_ = std::move(inv_std);
  return n;
}

void ObservationNormalizer::ApplyToBatch(TransitionBatch& batch) const {
  const auto dim = static_cast<size_t>(batch.obs_dim());
  for (nn::Matrix* m : {&batch.s, &batch.s_next, &batch.s_n}) {
    // Columns are contiguous (column-major): normalise each in place.
    for (Eigen::Index c = 0; c < m->cols(); ++c) ApplyTo(m->col(c).data(), dim, m->col(c).data());
  }
}

void ObservationNormalizer::Apply(std::vector<float>& obs) const { ApplyTo(obs.data(), obs.size(), obs.data()); }

void ObservationNormalizer::ApplyTo(const float* in, size_t n, float* out) const {
  if (n != mean_.size()) throw std::invalid_argument("ObservationNormalizer: wrong observation size");
  for (size_t i = 0; i < n; ++i) out[i] = std::clamp((in[i] - mean_[i]) * inv_std_[i], -kClip, kClip);
}

nn::Mlp ObservationNormalizer::AsNetwork() const {
  const int dim = static_cast<int>(mean_.size());
  nn::Mlp net(nn::MlpSpec{{dim, dim}, nn::Activation::kLinear}, 0);
  net.params().setZero();
  for (int i = 0; i < dim; ++i) {
    net.params()[static_cast<Eigen::Index>(i) * dim + i] = inv_std_[static_cast<size_t>(i)];  // W row-major
    net.params()[static_cast<Eigen::Index>(dim) * dim + i] = -mean_[static_cast<size_t>(i)] * inv_std_[static_cast<size_t>(i)];
  }
  return net;
}

StatusOr<ObservationNormalizer> ObservationNormalizer::FromNetwork(const nn::Mlp& net) {
  const auto& spec = net.spec();
  if (spec.sizes.size() != 2 || spec.sizes[0] != spec.sizes[1] || spec.output != nn::Activation::kLinear) {
    return Status::Invalid("normalizer: not a square linear layer");
  }
  const int dim = spec.sizes[0];
  ObservationNormalizer n;
  for (int i = 0; i < dim; ++i) {
    const float inv = net.params()[static_cast<Eigen::Index>(i) * dim + i];
    if (!std::isfinite(inv) || !(inv > 0.0f)) return Status::Invalid("normalizer: a scale that is not finite and > 0");
    n.inv_std_.push_back(inv);
    n.mean_.push_back(-net.params()[static_cast<Eigen::Index>(dim) * dim + i] / inv);
  }
  return n;
}

}  // namespace ddpgfd::core
