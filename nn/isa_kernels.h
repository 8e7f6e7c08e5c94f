#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace ddpgfd::nn {

// The numeric kernels the networks spend their time in -- the layers' three
// matrix products, what follows them (bias, layer norm, activation, and their
// backward), L2 and Adam -- compiled once per x86-64 micro-architecture
// level into every binary (nn/kernels/isa_kernels_variant.cc; the build keeps
// each copy's inline code private to it: cmake/privatize_inline_symbols.sh),
// the widest level the CPU runs picked at start-up, as OpenBLAS and PyTorch
// do. A portable build thus runs AVX-512 products on a CPU that has them and
// SSE2 ones on any x86-64. The boundary is plain pointers: Eigen types are not
// shared between levels (their alignment and code differ).
//
// Matrices are float32 and dense; "col-major m x n, leading dimension m".
struct IsaKernels {
  const char* name;  // "x86-64" (SSE2), "x86-64-v2" (SSE4.2), "x86-64-v3" (AVX2, FMA), "x86-64-v4" (AVX-512)
  // out (m x n, col-major) = W (m x k, row-major) * x (k x n, col-major): a layer's forward.
  void (*forward)(const float* w, const float* x, float* out, int m, int k, int n);
  // dW (m x k, row-major) += d (m x n, col-major) * x^T (x: k x n, col-major): a weight gradient.
  void (*weight_grad)(const float* d, const float* x, float* dw, int m, int k, int n);
  // g (k x n, col-major) = W^T (W: m x k, row-major) * d (m x n, col-major): the gradient below.
  void (*input_grad)(const float* w, const float* d, float* g, int m, int k, int n);
  // After a layer's product, per column of pre (m x n, col-major): pre += b;
  // with layer_norm, normed = (pre - mean) / sqrt(var + 1e-5) over the column
  // and inv_std[j] = 1 / sqrt(var + 1e-5) (both unused, may be null, without);
  // post = act(normed or pre). `act` is an nn::Activation (nn/mlp.h): 0 linear,
  // 1 ReLU, 2 tanh.
  void (*activate)(const float* b, float* pre, float* normed, float* inv_std, float* post, int m, int n, int act,
                   bool layer_norm);
  // Backward through `activate`: delta (m x n) holds dLoss/dpost on entry and
  // dLoss/dpre on return (the ReLU's and tanh's derivatives read from post);
  // bias_grad (m), when not null, += delta's row sums.
  void (*activate_backward)(const float* normed, const float* inv_std, const float* post, float* delta,
                            float* bias_grad, int m, int n, int act, bool layer_norm);
  // y += a * x over n floats (L2's gradient).
  void (*axpy)(float* y, const float* x, float a, int64_t n);
  // sum of x^2 over n floats, accumulated in double (L2's value).
  double (*sum_squares)(const float* x, int64_t n);
  // Adam (nn/adam.h) over n parameters: c1, c2 the bias corrections 1 - beta^t.
  void (*adam)(float* params, const float* grads, float* m, float* v, int64_t n, float lr, float beta1, float beta2,
               float eps, float c1, float c2);
  // This copy's own Eigen thread count (each level has its own Eigen state).
  void (*set_threads)(int threads);
  // The core's peak float rate at this level (bench/run learner): `iterations`
  // rounds of 12 independent register-resident multiply-adds of this level's
  // widest vectors (FMA from v3 on). Returns the floating-point operations done.
  double (*peak_flops_loop)(int64_t iterations);
};

// Every level compiled in, narrowest first, and whether this CPU runs it.
struct IsaLevel {
  const IsaKernels* kernels;
  bool runnable;
};
const std::vector<IsaLevel>& IsaLevels();

// The kernels in use: the widest runnable level unless SelectKernels chose.
const IsaKernels& Kernels();

// Why `choice` cannot be selected ("'avx9000' is not one of auto | x86-64 |
// ...", "x86-64-v4 is not supported by this CPU"), or "" when it can.
std::string KernelsChoiceProblem(const std::string& choice);

// "Name (this CPU runs: x86-64, x86-64-v2, ...)" of the level in use, for start-up logs.
std::string DescribeKernels();

// "auto" (the widest this CPU runs) or a level's name. Throws
// std::invalid_argument naming the choices for an unknown name or a level
// this CPU cannot run. Process-wide; call at start-up, before the threads that
// compute. Returns the level now in use.
const IsaKernels& SelectKernels(const std::string& choice);

}  // namespace ddpgfd::nn
