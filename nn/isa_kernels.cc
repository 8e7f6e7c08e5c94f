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
// registers they use (XCR0), per level as GCC defines them (psABI levels).
std::vector<IsaLevel> FindLevels() {
  __builtin_cpu_init();
  return {{&isa_x86_64::kKernels, true},
          {&isa_x86_64_v2::kKernels, __builtin_cpu_supports("x86-64-v2") != 0},
          {&isa_x86_64_v3::kKernels, __builtin_cpu_supports("x86-64-v3") != 0},
          {&isa_x86_64_v4::kKernels, __builtin_cpu_supports("x86-64-v4") != 0}};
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
