#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace ddpgfd::replay {

// Binary sum tree over `capacity` leaves in double precision: O(log n) update,
// prefix-sum search and range sums. Rebuild() recomputes every inner node from
// the leaves, removing floating-point drift from many incremental updates.
class SumTree {
 public:
  explicit SumTree(int64_t capacity);

  int64_t capacity() const { return capacity_; }
  void Set(int64_t index, double value);
  double Get(int64_t index) const { return nodes_[static_cast<size_t>(leaf0_ + index)]; }
  double Total() const { return nodes_[1]; }
  // Sum of leaves [0, end).
  double PrefixSum(int64_t end) const;
  // The leaf i with PrefixSum(i) <= target < PrefixSum(i + 1), skipping zero
  // leaves; target is clamped into [0, Total()).
  int64_t Find(double target) const;
  // Find() for n targets at once, out[i] = Find(targets[i]); targets[] is used
  // as scratch (overwritten). The descents run level by level with the next
  // level's nodes prefetched, so the cache misses of a tree far larger than
  // the cache overlap instead of queueing one after another.
  void FindBatch(double* targets, int n, int64_t* out) const;
  void Rebuild();

 private:
  // One step down from inner node `node` towards `target` (reduced on the way).
  size_t Child(size_t node, double& target) const;

  int64_t capacity_;
  int64_t leaf0_;  // index of leaf 0 in nodes_ (a power of two); node k has children 2k, 2k+1
  std::vector<double> nodes_;
};

}  // namespace ddpgfd::replay
