// One x86-64 level's copy of the kernels of nn/isa_kernels.h: compiled once
// per level with that level's -march (nn/CMakeLists.txt), names in the
// namespace DDPGFD_ISA_NS, its inline code (Eigen's) made private to it after
// compilation (cmake/privatize_inline_symbols.sh). Nothing here may run at
// load time: a level the CPU lacks is linked in but never called.
#include <Eigen/Core>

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

void Adam(float* params, const float* grads, float* m, float* v, int64_t n, float lr, float beta1, float beta2, float eps,
          float c1, float c2) {
  Eigen::Map<Vec> p(params, n), mm(m, n), vv(v, n);
  const Eigen::Map<const Vec> g(grads, n);
  mm = beta1 * mm + (1.0f - beta1) * g;               // m_t = b1 m + (1 - b1) g
  vv = beta2 * vv + (1.0f - beta2) * g.cwiseProduct(g);  // v_t = b2 v + (1 - b2) g^2
  p.array() -= lr * (mm.array() / c1) / ((vv.array() / c2).sqrt() + eps);
}

void SetThreads(int threads) { Eigen::setNbThreads(threads); }

}  // namespace

extern const IsaKernels kKernels;
const IsaKernels kKernels{DDPGFD_ISA_NAME, Forward, WeightGrad, InputGrad, Adam, SetThreads};

}  // namespace ddpgfd::nn::DDPGFD_ISA_NS
