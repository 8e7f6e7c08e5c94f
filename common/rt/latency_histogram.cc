#include "common/rt/latency_histogram.h"

#include <algorithm>
#include <cmath>

namespace ddpgfd::rt {

size_t LatencyHistogram::BinOf(int64_t us) {
  if (us < 0) us = 0;
  if (us < kFineUs) return static_cast<size_t>(us);
  if (us < kCoarseEndUs) return kFineBins + static_cast<size_t>((us - kFineUs) / kCoarseStepUs);
  return kBins - 1;
}

int64_t LatencyHistogram::UpperBoundOf(size_t bin) {
  if (bin < kFineBins) return static_cast<int64_t>(bin);
  if (bin < kFineBins + kCoarseBins) return kFineUs + static_cast<int64_t>(bin - kFineBins + 1) * kCoarseStepUs;
  return kCoarseEndUs;
}

// One writer: load + store instead of a locked read-modify-write.
void LatencyHistogram::Record(int64_t us) {
  auto& bin = bins_[BinOf(us)];
  bin.store(bin.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  total_.store(total_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  if (us > max_.load(std::memory_order_relaxed)) max_.store(us, std::memory_order_relaxed);
}

double LatencyHistogram::Quantile(double q) const {
  const int64_t total = count();
  if (total == 0) return 0.0;
  const auto need = static_cast<int64_t>(std::max(1.0, std::ceil(q * static_cast<double>(total) - 1e-9)));
  int64_t seen = 0;
  for (size_t b = 0; b < kBins; ++b) {
    seen += bins_[b].load(std::memory_order_relaxed);
    if (seen >= need) {
      // The overflow bin has no upper bound but the maximum.
      return b == kBins - 1 ? static_cast<double>(max_us()) : static_cast<double>(std::min(UpperBoundOf(b), max_us()));
    }
  }
  return static_cast<double>(max_us());
}

}  // namespace ddpgfd::rt
