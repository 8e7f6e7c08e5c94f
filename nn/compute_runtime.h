#pragma once

namespace ddpgfd::nn {

// Process-wide settings of the network arithmetic, applied once (the first
// Mlp or SetComputeThreads call does it):
// - Eigen's products use one thread until SetComputeThreads asks for more
//   (OpenMP would otherwise take every core, and parallel tests would fight);
// - glibc malloc keeps freed memory instead of returning it to the kernel:
//   Eigen allocates its GEMM packing buffers (>= 256 kB at 256-wide layers) on
//   every product, and trimming/unmapping them made each product page-fault,
//   halving single-thread GEMM speed (docs/BENCHMARKS.md).
void InitComputeRuntime();

// Threads Eigen's matrix products use (OpenMP). A process sets it once at
// start-up (`--threads`).
void SetComputeThreads(int threads);
int ComputeThreads();

}  // namespace ddpgfd::nn
