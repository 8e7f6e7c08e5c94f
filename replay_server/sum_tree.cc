#include "replay_server/sum_tree.h"

#include <stdexcept>

namespace ddpgfd::replay {

SumTree::SumTree(int64_t capacity) : capacity_(capacity) {
  if (capacity < 1) throw std::invalid_argument("SumTree capacity must be >= 1");
  leaf0_ = 1;
  while (leaf0_ < capacity) leaf0_ *= 2;
  nodes_.assign(static_cast<size_t>(2 * leaf0_), 0.0);
}

void SumTree::Set(int64_t index, double value) {
  auto node = static_cast<size_t>(leaf0_ + index);
  const double change = value - nodes_[node];
  nodes_[node] = value;
  for (node /= 2; node >= 1; node /= 2) nodes_[node] += change;
}

double SumTree::PrefixSum(int64_t end) const {
  // Walk from the root towards leaf `end`, adding every left sibling passed.
  double sum = 0.0;
  if (end <= 0) return 0.0;
  if (end >= leaf0_) return Total();
  size_t node = 1;
  int64_t lo = 0, span = leaf0_;
  while (span > 1) {
    span /= 2;
    if (end >= lo + span) {
      sum += nodes_[2 * node];
      node = 2 * node + 1;
      lo += span;
    } else {
      node = 2 * node;
    }
  }
  return sum;
}

size_t SumTree::Child(size_t node, double& target) const {
  const double left = nodes_[2 * node];
  // Go right when the target lies past the left sum, or the left is empty
  // (drift could otherwise land on a zero leaf).
  if (target >= left && nodes_[2 * node + 1] > 0.0) {
    target -= left;
    return 2 * node + 1;
  }
  return left > 0.0 ? 2 * node : 2 * node + 1;
}

int64_t SumTree::Find(double target) const {
  if (target < 0.0) target = 0.0;
  size_t node = 1;
  while (node < static_cast<size_t>(leaf0_)) node = Child(node, target);
  return static_cast<int64_t>(node) - leaf0_;
}

void SumTree::FindBatch(double* targets, int n, int64_t* out) const {
  // out[] holds each descent's current node and targets[] what is left of its target.
  for (int i = 0; i < n; ++i) {
    if (targets[i] < 0.0) targets[i] = 0.0;
    out[i] = 1;
  }
  const auto leaf0 = static_cast<size_t>(leaf0_);
  for (size_t level = 1; level < leaf0; level *= 2) {
    for (int i = 0; i < n; ++i) {
      const size_t node = Child(static_cast<size_t>(out[i]), targets[i]);
      out[i] = static_cast<int64_t>(node);
      if (2 * node < nodes_.size()) __builtin_prefetch(&nodes_[2 * node]);  // both children: one line
    }
  }
  for (int i = 0; i < n; ++i) out[i] -= leaf0_;
}

void SumTree::Rebuild() {
  for (size_t node = static_cast<size_t>(leaf0_) - 1; node >= 1; --node) nodes_[node] = nodes_[2 * node] + nodes_[2 * node + 1];
}

}  // namespace ddpgfd::replay
