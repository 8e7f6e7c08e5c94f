#pragma once

#include <cstdint>
#include <vector>

#include "common/status.h"
#include "core/transition.h"
#include "nn/mlp.h"

namespace ddpgfd::core {

// x_norm = (x - mean) / std per observation dimension, fixed for a run. The
// insertion tasks mix joint torques of tens of N m with a socket position
// that varies by +-2 cm; unscaled, the networks barely see the one thing the
// policy must read. std is taken from observations the caller gathers (the
// trainer: episodes of uniform random actions, the same for every method);
// a dimension that never varies keeps scale 1. Normalized values are clipped
// to +-kClip: a state far outside what was seen (an arm at a joint limit)
// must not reach the networks as a huge input.
class ObservationNormalizer {
 public:
  static constexpr float kClip = 5.0f;

  ObservationNormalizer() = default;
  static ObservationNormalizer FromSamples(const std::vector<std::vector<float>>& observations);
  static ObservationNormalizer Identity(int dim);
  // From the two vectors (a policy_weights_t carries them); an error when
  // they differ in size or a scale is not finite and > 0.
  static StatusOr<ObservationNormalizer> FromMeanInvStd(std::vector<float> mean, std::vector<float> inv_std);

  void Apply(std::vector<float>& obs) const;
  // out[i] = the normalised in[i] for the n = dim values of one observation
  // (throws std::invalid_argument when n is not the dimension); in may be out.
  void ApplyTo(const float* in, size_t n, float* out) const;
  // The observation rows of a batch (s, s_next, s_n), in place.
  void ApplyToBatch(TransitionBatch& batch) const;
  std::vector<float> Applied(std::vector<float> obs) const {
    Apply(obs);
    return obs;
  }
  // The same affine map as a linear layer (W = diag(1/std), b = -mean/std; the
  // clip is applied by whoever uses it), so it travels in network files next
  // to the actor ("normalizer").
  nn::Mlp AsNetwork() const;
  // An error when `network` is not such a layer.
  static StatusOr<ObservationNormalizer> FromNetwork(const nn::Mlp& network);

  const std::vector<float>& mean() const { return mean_; }
  const std::vector<float>& inv_std() const { return inv_std_; }

 private:
  std::vector<float> mean_, inv_std_;
};

}  // namespace ddpgfd::core
