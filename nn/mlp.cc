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
    const int rows = spec_.sizes[i];
    Matrix& pre = ws.pre[i];
    pre.resize(rows, cols);  // no-op when the shape is unchanged
    ws.post[i].resize(rows, cols);
    // a = W x + b   (one GEMM per layer), then the norm and activation
    kernels.forward(params_.data() + WeightOffset(l), ws.post[i - 1].data(), pre.data(), rows, spec_.sizes[i - 1], cols);
    const bool last = l == layers - 1;
    const bool norm = !last && spec_.hidden_layer_norm;
    if (norm) {
      ws.normed[i].resize(rows, cols);
      ws.inv_std[i].resize(cols);
    }
    kernels.activate(params_.data() + BiasOffset(l), pre.data(), norm ? ws.normed[i].data() : nullptr,
                     norm ? ws.inv_std[i].data() : nullptr, ws.post[i].data(), rows, cols,
                     static_cast<int>(last ? spec_.output : Activation::kRelu), norm);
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
    const bool norm = !last && spec_.hidden_layer_norm;
    const auto cols = static_cast<int>(delta.cols());
    // dL/dpre from dL/dpost; dL/db = its row sums
    kernels.activate_backward(norm ? ws.normed[i].data() : nullptr, norm ? ws.inv_std[i].data() : nullptr,
                              ws.post[i].data(), delta.data(), accumulate_params ? grads_.data() + BiasOffset(l) : nullptr,
                              spec_.sizes[i], cols, static_cast<int>(last ? spec_.output : Activation::kRelu), norm);
    if (accumulate_params) {
      // dL/dW = delta x^T
      kernels.weight_grad(delta.data(), ws.post[i - 1].data(), grads_.data() + WeightOffset(l), spec_.sizes[i],
                          spec_.sizes[i - 1], cols);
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
    Kernels().axpy(grads_.data() + WeightOffset(l), params_.data() + WeightOffset(l), lambda, BiasOffset(l) - WeightOffset(l));
  }
}

double Mlp::L2Norm2Half() const {
  double sum = 0.0;
  for (int l = 0; l < spec_.num_layers(); ++l) {
    sum += Kernels().sum_squares(params_.data() + WeightOffset(l), BiasOffset(l) - WeightOffset(l));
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
