#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace ddpgfd::rt {

// Durations in microseconds, counted into fixed bins by one writer (the
// loop: O(1), no allocation, no lock) and read at any time by other threads
// (relaxed atomics: a reader may see a count one sample behind, never a torn
// one). Bins: 1 us wide below 2 ms, 100 us wide below 100 ms, one overflow
// bin; the maximum is kept exactly.
class LatencyHistogram {
 public:
  void Record(int64_t us);

  int64_t count() const { return total_.load(std::memory_order_relaxed); }
  int64_t max_us() const { return max_.load(std::memory_order_relaxed); }
  // The smallest bin bound b such that a fraction >= q of the samples is <= b
  // (q in (0, 1]); 0 when empty.
  double Quantile(double q) const;

 private:
  static constexpr int64_t kFineUs = 2000, kCoarseStepUs = 100, kCoarseEndUs = 100'000;
  static constexpr size_t kFineBins = kFineUs;
  static constexpr size_t kCoarseBins = (kCoarseEndUs - kFineUs) / kCoarseStepUs;
  static constexpr size_t kBins = kFineBins + kCoarseBins + 1;
  static size_t BinOf(int64_t us);
  static int64_t UpperBoundOf(size_t bin);

  std::array<std::atomic<int64_t>, kBins> bins_{};
  std::atomic<int64_t> total_{0}, max_{0};
};

}  // namespace ddpgfd::rt
