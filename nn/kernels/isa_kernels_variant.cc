// One x86-64 level's copy of the kernels of nn/isa_kernels.h: compiled once
// per level with that level's -march (nn/CMakeLists.txt), names in the
// namespace DDPGFD_ISA_NS, its inline code (Eigen's) made private to it after
// compilation (cmake/privatize_inline_symbols.sh). Nothing here may run at
// load time: a level the CPU lacks is linked in but never called.
// GCC 12's avx512fintrin.h trips -Wmaybe-uninitialized inside Eigen's AVX-512
// sqrt (a false positive in a system header, fatal under -Werror); a pragma,
// not a flag, so that clang-tidy reads this file's compile command unharmed.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/Core>

#include <algorithm>
#include <cmath>

#include "nn/isa_kernels.h"

#if !defined(DDPGFD_ISA_NS) || !defined(DDPGFD_ISA_NAME)
#error "compiled per level by nn/CMakeLists.txt"
#endif

namespace ddpgfd::nn::DDPGFD_ISA_NS {
namespace {

using ColMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vec = Eigen::Matrix<float, Eigen::Dynamic, 1>;

void Forward(const float* w, const float* x, float* out, int m, int k, int n) {
  Eigen::Map<ColMajor>(out, m, n).noalias() = Eigen::Map<const RowMajor>(w, m, k) * Eigen::Map<const ColMajor>(x, k, n);
}

void WeightGrad(const float* d, const float* x, float* dw, int m, int k, int n) {
  Eigen::Map<RowMajor>(dw, m, k).noalias() +=
      Eigen::Map<const ColMajor>(d, m, n) * Eigen::Map<const ColMajor>(x, k, n).transpose();
}

void InputGrad(const float* w, const float* d, float* g, int m, int k, int n) {
  Eigen::Map<ColMajor>(g, k, n).noalias() =
      Eigen::Map<const RowMajor>(w, m, k).transpose() * Eigen::Map<const ColMajor>(d, m, n);
}

namespace ei = Eigen::internal;
using P = ei::packet_traits<float>::type;
constexpr int kWidth = ei::packet_traits<float>::size;

// The packet at i of a column of m floats; past the column's end (the last,
// partial packet) the lanes hold `pad`. Every element goes through the same
// instructions wherever the buffer lies (see Adam below for why that matters).
P LoadAt(const float* x, int64_t i, int64_t m, float pad) {
  if (i + kWidth <= m) return ei::ploadu<P>(x + i);
  float tmp[kWidth];
  std::fill_n(tmp, kWidth, pad);
  std::copy_n(x + i, m - i, tmp);
  return ei::ploadu<P>(tmp);
}

void StoreAt(float* x, int64_t i, int64_t m, const P& v) {
  if (i + kWidth <= m) return ei::pstoreu(x + i, v);
  float tmp[kWidth];
  ei::pstoreu(tmp, v);
  std::copy_n(tmp, m - i, x + i);
}

// nn::Activation's values (nn/mlp.h; this file sees no Eigen type of the baseline's).
constexpr int kRelu = 1, kTanh = 2;

P Act(int act, const P& v) {
  if (act == kRelu) return ei::pmax(v, ei::pzero(v));
  if (act == kTanh) return ei::ptanh(v);
  return v;
}

// Sums over one column's m floats, packet by packet (the padded lanes add 0).
float ColumnSum(const float* x, int m) {
  P acc = ei::pzero(P{});
  for (int i = 0; i < m; i += kWidth) acc = ei::padd(acc, LoadAt(x, i, m, 0.0f));
  return ei::predux(acc);
}

float CentredSquares(const float* x, int m, float mean) {
  P acc = ei::pzero(P{});
  const P mu = ei::pset1<P>(mean);
  for (int i = 0; i < m; i += kWidth) {
    const P c = ei::psub(LoadAt(x, i, m, mean), mu);  // padded lanes: mean - mean = 0
    acc = ei::padd(acc, ei::pmul(c, c));
  }
  return ei::predux(acc);
}

float ColumnDot(const float* x, const float* y, int m) {
  P acc = ei::pzero(P{});
  for (int i = 0; i < m; i += kWidth) acc = ei::padd(acc, ei::pmul(LoadAt(x, i, m, 0.0f), LoadAt(y, i, m, 0.0f)));
  return ei::predux(acc);
}

// x[0, m) += y[0, m): full packets, then single floats -- an addition rounds
// the same either way, so the split cannot depend on where x lies.
void AddTo(float* x, const float* y, int m) {
  int i = 0;
  for (; i + kWidth <= m; i += kWidth) ei::pstoreu(x + i, ei::padd(ei::ploadu<P>(x + i), ei::ploadu<P>(y + i)));
  for (; i < m; ++i) x[i] += y[i];
}

void Activate(const float* b, float* pre, float* normed, float* inv_std, float* post, int m, int n, int act,
              bool layer_norm) {
  constexpr float kEps = 1e-5f;  // PyTorch's and flax's default
  for (int j = 0; j < n; ++j) AddTo(pre + static_cast<int64_t>(j) * m, b, m);
  const int64_t size = static_cast<int64_t>(m) * n;
  if (!layer_norm) {
    // Elementwise over the whole matrix (an output layer of 1 or 7 rows is then not 64 partial packets).
    for (int64_t i = 0; i < size; i += kWidth) StoreAt(post, i, size, Act(act, LoadAt(pre, i, size, 0.0f)));
    return;
  }
  const float inv_m = 1.0f / static_cast<float>(m);
  for (int j = 0; j < n; ++j) {
    const float* p = pre + static_cast<int64_t>(j) * m;
    float* q = post + static_cast<int64_t>(j) * m;
    float* nm = normed + static_cast<int64_t>(j) * m;
    // Two passes (mean, then the centred squares): no cancellation.
    const float mean = ColumnSum(p, m) * inv_m;
    const float inv = 1.0f / std::sqrt(CentredSquares(p, m, mean) * inv_m + kEps);
    inv_std[j] = inv;
    const P mu = ei::pset1<P>(mean), scale = ei::pset1<P>(inv);
    for (int i = 0; i < m; i += kWidth) {
      const P v = ei::pmul(ei::psub(LoadAt(p, i, m, 0.0f), mu), scale);
      StoreAt(nm, i, m, v);
      StoreAt(q, i, m, Act(act, v));
    }
  }
}

void ActivateBackward(const float* normed, const float* inv_std, const float* post, float* delta, float* bias_grad,
                      int m, int n, int act, bool layer_norm) {
  const P zero = ei::pzero(P{}), one = ei::pset1<P>(1.0f);
  const int64_t size = static_cast<int64_t>(m) * n;
  if (act != 0) {
    for (int64_t i = 0; i < size; i += kWidth) {
      const P g = LoadAt(delta, i, size, 0.0f), y = LoadAt(post, i, size, 0.0f);
      // ReLU: g where post > 0 (post = relu(x) > 0 exactly where x > 0); tanh: g (1 - post^2).
      StoreAt(delta, i, size, act == kRelu ? ei::pand(g, ei::pcmp_lt(zero, y)) : ei::pmul(g, ei::psub(one, ei::pmul(y, y))));
    }
  }
  const float inv_m = 1.0f / static_cast<float>(m);
  for (int j = 0; j < n; ++j) {
    float* d = delta + static_cast<int64_t>(j) * m;
    if (layer_norm) {
      // dL/dpre = inv_std (g - mean(g) - normed mean(g normed)), per column.
      const float* nm = normed + static_cast<int64_t>(j) * m;
      const P mean_g = ei::pset1<P>(ColumnSum(d, m) * inv_m), mean_gn = ei::pset1<P>(ColumnDot(d, nm, m) * inv_m),
              scale = ei::pset1<P>(inv_std[j]);
      for (int i = 0; i < m; i += kWidth) {
        const P v = ei::psub(ei::psub(LoadAt(d, i, m, 0.0f), mean_g), ei::pmul(LoadAt(nm, i, m, 0.0f), mean_gn));
        StoreAt(d, i, m, ei::pmul(v, scale));
      }
    }
    if (bias_grad != nullptr) AddTo(bias_grad, d, m);
  }
}

void Axpy(float* y, const float* x, float a, int64_t n) {
  const P scale = ei::pset1<P>(a);
  for (int64_t i = 0; i < n; i += kWidth) StoreAt(y, i, n, ei::padd(LoadAt(y, i, n, 0.0f), ei::pmul(scale, LoadAt(x, i, n, 0.0f))));
}

double SumSquares(const float* x, int64_t n) {
  // Eight running sums by index (not by address): the same order wherever x lies.
  constexpr int kLanes8 = 8;
  double acc[kLanes8] = {};
  int64_t i = 0;
  for (; i + kLanes8 <= n; i += kLanes8) {
    for (int l = 0; l < kLanes8; ++l) acc[l] += static_cast<double>(x[i + l]) * static_cast<double>(x[i + l]);
  }
  for (int l = 0; i < n; ++i, ++l) acc[l] += static_cast<double>(x[i]) * static_cast<double>(x[i]);
  double sum = 0.0;
  for (double a : acc) sum += a;
  return sum;
}

// Every element goes through the same vector instructions, the last partial
// vector too (through a padded copy): a result must not depend on where the
// heap put the buffers. Eigen's own loop peels a scalar head up to the next
// aligned address, and its scalar and vector paths round differently (exact
// vs approximated sqrt, separate vs fused multiply-subtract): a learner whose
// parameters malloc placed 16 bytes further along trained differently.
void Adam(float* params, const float* grads, float* m, float* v, int64_t n, float lr, float beta1, float beta2, float eps,
          float c1, float c2) {
  const P b1 = ei::pset1<P>(beta1), one_b1 = ei::pset1<P>(1.0f - beta1), b2 = ei::pset1<P>(beta2),
          one_b2 = ei::pset1<P>(1.0f - beta2), rate = ei::pset1<P>(lr), inv_c1 = ei::pset1<P>(1.0f / c1),
          inv_c2 = ei::pset1<P>(1.0f / c2), epsilon = ei::pset1<P>(eps);
  auto step = [&](float* p, const float* g, float* mm, float* vv) {
    const P gp = ei::ploadu<P>(g);
    const P mt = ei::padd(ei::pmul(b1, ei::ploadu<P>(mm)), ei::pmul(one_b1, gp));                // m_t = b1 m + (1 - b1) g
    const P vt = ei::padd(ei::pmul(b2, ei::ploadu<P>(vv)), ei::pmul(one_b2, ei::pmul(gp, gp)));  // v_t = b2 v + (1 - b2) g^2
    // p -= lr (m_t / c1) / (sqrt(v_t / c2) + eps)
    const P denom = ei::padd(ei::psqrt(ei::pmul(vt, inv_c2)), epsilon);
    ei::pstoreu(p, ei::psub(ei::ploadu<P>(p), ei::pdiv(ei::pmul(rate, ei::pmul(mt, inv_c1)), denom)));
    ei::pstoreu(mm, mt);
    ei::pstoreu(vv, vt);
  };
  int64_t i = 0;
  for (; i + kWidth <= n; i += kWidth) step(params + i, grads + i, m + i, v + i);
  if (i < n) {
    float p[kWidth] = {}, g[kWidth] = {}, mm[kWidth] = {}, vv[kWidth] = {};
    const int64_t rest = n - i;
    std::copy_n(params + i, rest, p), std::copy_n(grads + i, rest, g), std::copy_n(m + i, rest, mm), std::copy_n(v + i, rest, vv);
    step(p, g, mm, vv);
    std::copy_n(p, rest, params + i), std::copy_n(mm, rest, m + i), std::copy_n(vv, rest, v + i);
  }
}

void SetThreads(int threads) { Eigen::setNbThreads(threads); }

// The widest vector of the level (the -march this file is compiled with).
#if defined(__AVX512F__)
#define DDPGFD_VECTOR_BYTES 64
#elif defined(__AVX__)
#define DDPGFD_VECTOR_BYTES 32
#else
#define DDPGFD_VECTOR_BYTES 16
#endif
using Packet = float __attribute__((vector_size(DDPGFD_VECTOR_BYTES)));
constexpr int kLanes = DDPGFD_VECTOR_BYTES / 4;

double PeakFlopsLoop(int64_t iterations) {
  // 12 independent chains cover the FMA latency (4 cycles) on two ports; the
  // values converge to 1 (x <- 0.9999 x + 0.0001): no overflow, no denormals.
  constexpr int kChains = 12;
  Packet acc[kChains];
  for (int c = 0; c < kChains; ++c) {
    for (int l = 0; l < kLanes; ++l) acc[c][l] = 0.5f + 0.01f * static_cast<float>(c + l);
  }
  Packet a, b;
  for (int l = 0; l < kLanes; ++l) a[l] = 0.9999f, b[l] = 0.0001f;
  for (int64_t i = 0; i < iterations; ++i) {
    for (auto& x : acc) x = x * a + b;  // one FMA where the level has it (-ffp-contract=fast, GCC's default)
  }
  float sum = 0.0f;
  for (const auto& x : acc) {
    for (int l = 0; l < kLanes; ++l) sum += x[l];
  }
  volatile float sink = sum;  // keeps the loop
  (void)sink;
  return 2.0 * kChains * kLanes * static_cast<double>(iterations);
}

}  // namespace

extern const IsaKernels kKernels;
const IsaKernels kKernels{DDPGFD_ISA_NAME, Forward,  WeightGrad, InputGrad,  Activate,      ActivateBackward,
                          Axpy,            SumSquares, Adam,      SetThreads, PeakFlopsLoop};

}  // namespace ddpgfd::nn::DDPGFD_ISA_NS
