#include "nn/isa_kernels.h"

#include <atomic>
#include <stdexcept>

namespace ddpgfd::nn {

// One table per level, defined in its own copy of nn/kernels/isa_kernels_variant.cc.
namespace isa_x86_64 { extern const IsaKernels kKernels; }
namespace isa_x86_64_v2 { extern const IsaKernels kKernels; }
namespace isa_x86_64_v3 { extern const IsaKernels kKernels; }
namespace isa_x86_64_v4 { extern const IsaKernels kKernels; }

namespace {

// __builtin_cpu_supports checks the instructions and that the OS saves the
// registers they use (XCR0). GCC (which builds the project) knows the psABI
// levels by name -- every feature its -march=x86-64-vN may use. Clang 14,
// which only analyses the code here (clang-tidy, thread-safety), does not:
// it checks the levels' main features.
bool Supports(int level) {
#if defined(__GNUC__) && !defined(__clang__)
  switch (level) {
    case 2: return __builtin_cpu_supports("x86-64-v2") != 0;
    case 3: return __builtin_cpu_supports("x86-64-v3") != 0;
    case 4: return __builtin_cpu_supports("x86-64-v4") != 0;
    default: return true;
  }
#else
  const bool v2 = __builtin_cpu_supports("popcnt") && __builtin_cpu_supports("ssse3") &&
                  __builtin_cpu_supports("sse4.1") && __builtin_cpu_supports("sse4.2");
  const bool v3 = v2 && __builtin_cpu_supports("avx") && __builtin_cpu_supports("avx2") &&
                  __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("fma");
  const bool v4 = v3 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                  __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") &&
                  __builtin_cpu_supports("avx512vl");
  return level <= 1 || (level == 2 && v2) || (level == 3 && v3) || (level == 4 && v4);
#endif
}

std::vector<IsaLevel> FindLevels() {
  __builtin_cpu_init();
  return {{&isa_x86_64::kKernels, true},
          {&isa_x86_64_v2::kKernels, Supports(2)},
          {&isa_x86_64_v3::kKernels, Supports(3)},
          {&isa_x86_64_v4::kKernels, Supports(4)}};
}

const IsaKernels* Widest() {
  const IsaKernels* widest = nullptr;
  for (const IsaLevel& level : IsaLevels()) {
    if (level.runnable) widest = level.kernels;
  }
  return widest;
}

std::atomic<const IsaKernels*>& Selected() {
  static std::atomic<const IsaKernels*> selected{Widest()};
  return selected;
}

}  // namespace

const std::vector<IsaLevel>& IsaLevels() {
  static const std::vector<IsaLevel> levels = FindLevels();
  return levels;
}

const IsaKernels& Kernels() { return *Selected().load(std::memory_order_acquire); }

std::string KernelsChoiceProblem(const std::string& choice) {
  if (choice == "auto") return "";
  std::string names = "auto";
  for (const IsaLevel& level : IsaLevels()) {
    if (choice == level.kernels->name) return level.runnable ? "" : choice + " is not supported by this CPU";
    names += std::string(" | ") + level.kernels->name;
  }
  return "'" + choice + "' is not one of " + names;
}

const IsaKernels& SelectKernels(const std::string& choice) {
  if (const std::string problem = KernelsChoiceProblem(choice); !problem.empty()) throw std::invalid_argument(problem);
  const IsaKernels* chosen = Widest();
  for (const IsaLevel& level : IsaLevels()) {
    if (choice == level.kernels->name) chosen = level.kernels;
  }
  Selected().store(chosen, std::memory_order_release);
  return Kernels();
}

std::string DescribeKernels() {
  std::string runs;
  for (const IsaLevel& level : IsaLevels()) {
    if (level.runnable) runs += (runs.empty() ? "" : ", ") + std::string(level.kernels->name);
  }
  return std::string(Kernels().name) + " (this CPU runs: " + runs + ")";
}

}  // namespace ddpgfd::nn
