#include "nn/compute_runtime.h"

#include "nn/isa_kernels.h"

#include <malloc.h>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include <Eigen/Core>

#include <stdexcept>

namespace ddpgfd::nn {

void FlushDenormalsOnThisThread() {
#if defined(__SSE__)
  // MXCSR bit 15: flush-to-zero (results), bit 6: denormals-are-zero (inputs).
  _mm_setcsr(_mm_getcsr() | 0x8040u);
#endif
}

void InitComputeRuntime() {
  FlushDenormalsOnThisThread();  // per thread: MXCSR is thread state
  static const bool done = [] {
    Eigen::setNbThreads(1);
    for (const IsaLevel& level : IsaLevels()) {  // each level has its own copy of Eigen's state
      if (level.runnable) level.kernels->set_threads(1);
    }
    // Fixed thresholds (this also turns off glibc's dynamic adjustment):
    // blocks under 64 MiB come from the heap, and up to 256 MiB of free heap
    // top stays mapped.
    // NOLINTBEGIN(concurrency-mt-unsafe): inside a function-local static's initialiser, run once.
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    // NOLINTEND(concurrency-mt-unsafe)
    return true;
  }();
  (void)done;
}

void SetComputeThreads(int threads) {
  if (threads < 1) throw std::invalid_argument("compute threads must be >= 1");
  InitComputeRuntime();
  Eigen::setNbThreads(threads);
  for (const IsaLevel& level : IsaLevels()) {
    if (level.runnable) level.kernels->set_threads(threads);
  }
}

int ComputeThreads() {
  InitComputeRuntime();
  return Eigen::nbThreads();
}

}  // namespace ddpgfd::nn
