#include "nn/mlp.h"

#include "common/error.h"

#include "nn/compute_runtime.h"
#include "nn/isa_kernels.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace ddpgfd::nn {

void CheckLayerWidths(const std::vector<int>& widths, const std::string& key, size_t min_layers) {
  if (widths.size() < min_layers) throw StartupError(key + ": at least " + std::to_string(min_layers) + " hidden layer(s)");
  for (int w : widths) {
    if (w < 1 || w > 65536) throw StartupError(key + ": width " + std::to_string(w) + " is not in [1, 65536]");
  }
}

namespace {

void Activate(Activation act, const Matrix& pre, Matrix& post) {
  switch (act) {
    case Activation::kLinear: post = pre; break;
    case Activation::kRelu: post = pre.cwiseMax(0.0f); break;
    case Activation::kTanh: post = pre.array().tanh(); break;
  }
}

// delta = upstream * act'(pre), with post = act(pre) at hand.
void ActivationGrad(Activation act, const Matrix& pre, const Matrix& post, Matrix& delta) {
  switch (act) {
    case Activation::kLinear: break;
    case Activation::kRelu: delta.array() *= (pre.array() > 0.0f).cast<float>(); break;
    case Activation::kTanh: delta.array() *= 1.0f - post.array().square(); break;
  }
}

// Per column: normed = (pre - mean) / sqrt(var + eps), inv_std = its 1 / sqrt(var + eps).
// `mean` is scratch (kept in the workspace so that a call allocates nothing).
void LayerNormForward(const Matrix& pre, Matrix& normed, Eigen::RowVectorXf& inv_std, Eigen::RowVectorXf& mean) {
  constexpr float kEps = 1e-5f;  // PyTorch's and flax's default
  mean = pre.colwise().mean();
  normed = pre.rowwise() - mean;
  inv_std = ((normed.array().square().colwise().sum() / static_cast<float>(pre.rows())) + kEps).rsqrt().matrix();
  normed.array().rowwise() *= inv_std.array();
}

// delta holds dL/dnormed on entry and dL/dpre on return:
// dL/dpre = inv_std * (g - mean(g) - normed * mean(g . normed)), per column.
// `mean_g` and `mean_gn` are scratch.
void LayerNormBackward(const Matrix& normed, const Eigen::RowVectorXf& inv_std, Matrix& delta, Eigen::RowVectorXf& mean_g,
                       Eigen::RowVectorXf& mean_gn) {
  const float inv_n = 1.0f / static_cast<float>(delta.rows());
  mean_g = delta.colwise().sum() * inv_n;
  mean_gn = delta.cwiseProduct(normed).colwise().sum() * inv_n;
  delta.rowwise() -= mean_g;
  delta -= normed * mean_gn.asDiagonal();
  delta.array().rowwise() *= inv_std.array();
}

}  // namespace

int64_t MlpSpec::num_params() const {
  int64_t n = 0;
  for (int l = 0; l < num_layers(); ++l) n += static_cast<int64_t>(sizes[static_cast<size_t>(l) + 1]) * (sizes[static_cast<size_t>(l)] + 1);
  return n;
}

std::string ToString(Activation a) {
  switch (a) {
    case Activation::kLinear: return "linear";
    case Activation::kRelu: return "relu";
    case Activation::kTanh: return "tanh";
  }
  return "?";
}

Mlp::Mlp(MlpSpec spec, uint64_t seed) : spec_(std::move(spec)) {
  InitComputeRuntime();
  if (spec_.sizes.size() < 2) throw std::invalid_argument("MlpSpec needs an input and an output size");
  for (int s : spec_.sizes) {
    if (s <= 0) throw std::invalid_argument("MlpSpec sizes must be positive");
  }
  params_.setZero(spec_.num_params());
  grads_.setZero(spec_.num_params());
  int64_t offset = 0;
  std::mt19937_64 rng(seed);
  for (int l = 0; l < spec_.num_layers(); ++l) {
    const int in = spec_.sizes[static_cast<size_t>(l)], out = spec_.sizes[static_cast<size_t>(l) + 1];
    offsets_.push_back(offset);
    const bool last = l == spec_.num_layers() - 1;
    // Fan-in uniform (as DDPG and PyTorch's Linear); the last layer small.
    const float bound = last ? spec_.final_init : 1.0f / std::sqrt(static_cast<float>(in));
    std::uniform_real_distribution<float> u(-bound, bound);
    for (int64_t i = 0; i < static_cast<int64_t>(in) * out + out; ++i) params_[offset + i] = u(rng);
    offset += static_cast<int64_t>(in) * out + out;
  }
}

int64_t Mlp::BiasOffset(int l) const {
  return WeightOffset(l) + static_cast<int64_t>(spec_.sizes[static_cast<size_t>(l)]) * spec_.sizes[static_cast<size_t>(l) + 1];
}

Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Mlp::W(int l) const {
  return {params_.data() + WeightOffset(l), spec_.sizes[static_cast<size_t>(l) + 1], spec_.sizes[static_cast<size_t>(l)]};
}

Eigen::Map<const Vector> Mlp::b(int l) const { return {params_.data() + BiasOffset(l), spec_.sizes[static_cast<size_t>(l) + 1]}; }

const Matrix& Mlp::Forward(const Eigen::Ref<const Matrix>& input, MlpWorkspace& ws) const {
  const int layers = spec_.num_layers();
  ws.pre.resize(static_cast<size_t>(layers) + 1);
  ws.post.resize(static_cast<size_t>(layers) + 1);
  if (spec_.hidden_layer_norm) {
    ws.normed.resize(static_cast<size_t>(layers) + 1);
    ws.inv_std.resize(static_cast<size_t>(layers) + 1);
  }
  ws.post[0] = input;  // kept for the weight gradient of layer 1
  const IsaKernels& kernels = Kernels();
  const auto cols = static_cast<int>(input.cols());
  for (int l = 0; l < layers; ++l) {
    const auto i = static_cast<size_t>(l) + 1;
    Matrix& pre = ws.pre[i];
    pre.resize(spec_.sizes[i], cols);  // no-op when the shape is unchanged
    // a = W x + b   (one GEMM per layer)
    kernels.forward(params_.data() + WeightOffset(l), ws.post[i - 1].data(), pre.data(), spec_.sizes[i], spec_.sizes[i - 1], cols);
    pre.colwise() += b(l);
    const bool last = l == layers - 1;
    if (!last && spec_.hidden_layer_norm) {
      LayerNormForward(pre, ws.normed[i], ws.inv_std[i], ws.col_mean);
      Activate(Activation::kRelu, ws.normed[i], ws.post[i]);
    } else {
      Activate(last ? spec_.output : Activation::kRelu, pre, ws.post[i]);
    }
  }
  return ws.post.back();
}

void Mlp::Backward(const Eigen::Ref<const Matrix>& output_grad, MlpWorkspace& ws, bool accumulate_params,
                   bool input_grad) {
  const int layers = spec_.num_layers();
  const IsaKernels& kernels = Kernels();
  ws.delta.resize(static_cast<size_t>(layers) + 1);
  ws.delta.back() = output_grad;
  for (int l = layers - 1; l >= 0; --l) {
    const auto i = static_cast<size_t>(l) + 1;
    Matrix& delta = ws.delta[i];
    const bool last = l == layers - 1;
    if (!last && spec_.hidden_layer_norm) {
      ActivationGrad(Activation::kRelu, ws.normed[i], ws.post[i], delta);
      LayerNormBackward(ws.normed[i], ws.inv_std[i], delta, ws.col_mean, ws.col_mean2);
    } else {
      ActivationGrad(last ? spec_.output : Activation::kRelu, ws.pre[i], ws.post[i], delta);
    }
    const auto cols = static_cast<int>(delta.cols());
    if (accumulate_params) {
      // dL/dW = delta x^T
      kernels.weight_grad(delta.data(), ws.post[i - 1].data(), grads_.data() + WeightOffset(l), spec_.sizes[i],
                          spec_.sizes[i - 1], cols);
      Eigen::Map<Vector>(grads_.data() + BiasOffset(l), spec_.sizes[i]) += delta.rowwise().sum();
    }
    if (l == 0 && !input_grad) break;
    Matrix& below = l == 0 ? ws.input_grad : ws.delta[i - 1];
    below.resize(spec_.sizes[i - 1], cols);
    // dL/dx = W^T delta
    kernels.input_grad(params_.data() + WeightOffset(l), delta.data(), below.data(), spec_.sizes[i], spec_.sizes[i - 1], cols);
  }
}

void Mlp::AddL2Grad(float lambda) {
  for (int l = 0; l < spec_.num_layers(); ++l) {
    const int64_t n = BiasOffset(l) - WeightOffset(l);
    grads_.segment(WeightOffset(l), n) += lambda * params_.segment(WeightOffset(l), n);
  }
}

double Mlp::L2Norm2Half() const {
  double sum = 0.0;
  for (int l = 0; l < spec_.num_layers(); ++l) {
    const int64_t n = BiasOffset(l) - WeightOffset(l);
    sum += params_.segment(WeightOffset(l), n).cast<double>().squaredNorm();
  }
  return 0.5 * sum;
}

void Mlp::CopyFrom(const Mlp& other) {
  if (!(spec_ == other.spec_)) throw std::invalid_argument("CopyFrom: different network shapes");
  params_ = other.params_;
}

void Mlp::SoftUpdateFrom(const Mlp& other, float tau) {
  if (!(spec_ == other.spec_)) throw std::invalid_argument("SoftUpdateFrom: different network shapes");
  params_ = (1.0f - tau) * params_ + tau * other.params_;  // theta' <- tau theta + (1 - tau) theta'
}

}  // namespace ddpgfd::nn
