#pragma once

namespace ddpgfd::nn {

// Settings of the network arithmetic. Per calling thread, on every call
// (every Mlp constructor and SetComputeThreads calls it; threads started
// afterwards, OpenMP's included, inherit it):
// - denormal floats are flushed to zero (FTZ and DAZ). Weights and Adam
//   moments that decay towards zero become denormal, and x86 computes with
//   denormals ~100x slower: with them a slot run's 20,500 updates took 82 s,
//   with them flushed 6.7 s (2026-12-15), for values below 1.2e-38 that
//   change no result. PyTorch (set_flush_denormal) and TensorFlow do the same.
// Process-wide, applied once:
// - Eigen's products use one thread until SetComputeThreads asks for more
//   (OpenMP would otherwise take every core, and parallel tests would fight);
// - glibc malloc keeps freed memory instead of returning it to the kernel:
//   Eigen allocates its GEMM packing buffers on every product once they are
//   over EIGEN_STACK_ALLOCATION_LIMIT (512 kB here: wider than 256-wide
//   layers), and trimming/unmapping them made each product page-fault,
//   halving single-thread GEMM speed (docs/BENCHMARKS.md).
// - every x86-64 level's kernels (isa_kernels.h) get the same thread count:
//   each has its own copy of Eigen's state.
void InitComputeRuntime();
void FlushDenormalsOnThisThread();

// Threads Eigen's matrix products use (OpenMP). A process sets it once at
// start-up (`--threads`).
void SetComputeThreads(int threads);
int ComputeThreads();

}  // namespace ddpgfd::nn
