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

// Every element goes through the same vector instructions, the last partial
// vector too (through a padded copy): a result must not depend on where the
// heap put the buffers. Eigen's own loop peels a scalar head up to the next
// aligned address, and its scalar and vector paths round differently (exact
// vs approximated sqrt, separate vs fused multiply-subtract): a learner whose
// parameters malloc placed 16 bytes further along trained differently.
void Adam(float* params, const float* grads, float* m, float* v, int64_t n, float lr, float beta1, float beta2, float eps,
          float c1, float c2) {
  namespace ei = Eigen::internal;
  using P = ei::packet_traits<float>::type;
  constexpr int64_t kWidth = ei::packet_traits<float>::size;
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
const IsaKernels kKernels{DDPGFD_ISA_NAME, Forward, WeightGrad, InputGrad, Adam, SetThreads, PeakFlopsLoop};

}  // namespace ddpgfd::nn::DDPGFD_ISA_NS
