#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace ddpgfd::nn {

enum class Activation : int8_t { kLinear = 0, kRelu = 1, kTanh = 2 };

struct MlpSpec {
  std::vector<int> sizes;  // input, hidden..., output (at least input and output)
  Activation output = Activation::kLinear;  // hidden layers are ReLU
  // Initial weights of the last layer are uniform in +-final_init (DDPG's 3e-3,
  // so initial actions and values start near zero); others fan-in uniform.
  float final_init = 3e-3f;
  // Layer normalisation of every hidden layer's pre-activation (per sample, no
  // learned gain or bias) before its ReLU: RLPD/SERL put it in the critic so
  // that Q cannot grow without bound on actions the data never showed.
  bool hidden_layer_norm = false;

  int input_size() const { return sizes.front(); }
  int output_size() const { return sizes.back(); }
  int num_layers() const { return static_cast<int>(sizes.size()) - 1; }
  int64_t num_params() const;
  bool operator==(const MlpSpec& o) const {
    return sizes == o.sizes && output == o.output && hidden_layer_norm == o.hidden_layer_norm;
  }
};

// The one check of hidden layer widths (`--hidden 256 256`): at least
// `min_layers` layers (flags: 1; the update's own config also takes a linear
// network, 0), each in [1, 65536]; throws StartupError naming `key`.
void CheckLayerWidths(const std::vector<int>& widths, const std::string& key, size_t min_layers = 1);

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;  // column = one sample
using Vector = Eigen::Matrix<float, Eigen::Dynamic, 1>;

// Per-batch activations and scratch of one network, reused across calls so an
// update allocates nothing once the batch size is fixed.
struct MlpWorkspace {
  std::vector<Matrix> pre;   // pre-activation of layer l: W_l a_{l-1} + b_l
  std::vector<Matrix> normed;        // hidden_layer_norm: (pre - mean) / std per column
  std::vector<Eigen::RowVectorXf> inv_std;  // hidden_layer_norm: 1 / std per column
  std::vector<Matrix> post;  // activation of layer l; post[0] is the input
  std::vector<Matrix> delta; // dLoss/dpre of layer l (backward)
  Matrix input_grad;         // dLoss/dinput (backward)
};

// A multi-layer perceptron in float32 with all parameters in one flat vector
// (layer by layer: W_l row-major as out x in, then b_l), so Adam, target
// copies, L2 and serialisation work on one buffer.
class Mlp {
 public:
  Mlp() = default;
  Mlp(MlpSpec spec, uint64_t seed);  // seeded fan-in initialisation

  const MlpSpec& spec() const { return spec_; }
  Vector& params() { return params_; }
  const Vector& params() const { return params_; }
  Vector& grads() { return grads_; }

  // Forward for a batch (input: input_size x B). Returns the output (output_size x B),
  // which lives in `ws` until the next call with it.
  const Matrix& Forward(const Eigen::Ref<const Matrix>& input, MlpWorkspace& ws) const;

  // Backward after Forward on `ws`: dLoss/doutput -> adds dLoss/dparams into
  // grads() when accumulate_params, and fills ws.input_grad when input_grad
  // (skipping it saves the first layer's third GEMM when nobody reads it).
  void Backward(const Eigen::Ref<const Matrix>& output_grad, MlpWorkspace& ws, bool accumulate_params,
                bool input_grad = true);

  void ZeroGrads() { grads_.setZero(); }
  // grads += lambda * W for every weight matrix (not biases): the gradient of
  // lambda * 0.5 * sum(W^2).
  void AddL2Grad(float lambda);
  // 0.5 * sum of squared weights (biases excluded).
  double L2Norm2Half() const;

  // Target networks: copy (N' replacement) or Polyak average (soft, tau).
  void CopyFrom(const Mlp& other);
  void SoftUpdateFrom(const Mlp& other, float tau);

  // Views of layer l inside params() / grads().
  Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> W(int l) const;
  Eigen::Map<const Vector> b(int l) const;

 private:
  int64_t WeightOffset(int l) const { return offsets_[static_cast<size_t>(l)]; }
  int64_t BiasOffset(int l) const;

  MlpSpec spec_;
  std::vector<int64_t> offsets_;  // start of W_l in params_
  Vector params_;
  Vector grads_;
};

std::string ToString(Activation a);

}  // namespace ddpgfd::nn
