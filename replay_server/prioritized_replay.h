#pragma once

#include <cstdint>
#include <limits>
#include <mutex>
#include <optional>
#include <random>
#include <vector>

#include "replay_server/sum_tree.h"
#include "core/sampled_batch.h"
#include "core/transition.h"

namespace ddpgfd::replay {

struct ReplayConfig {
  int obs_dim = 0;
  int act_dim = 0;
  int64_t capacity = 1'000'000;    // agent region (FIFO)
  int64_t demo_capacity = 10'000;  // demonstration region (never evicted)
  double alpha = 0.3;              // P(i) = p_i^alpha / sum_k p_k^alpha
  double initial_priority = 1.0;   // max priority before any update
  double min_priority = 1e-8;      // a zero priority is stored as this (never unsampleable)
  double max_priority = std::numeric_limits<double>::infinity();  // updates above it are refused (rejected_priorities)
  int64_t rebuild_every = 1'000'000;  // tree writes between Rebuild()s (drift)
  // Not the paper's (RLPD, Ball et al. 2023: 0.5): the share of every batch
  // drawn from the demonstration region, the rest from the agent region, each
  // by priority within its region. 0: one prioritized draw over both (the
  // paper's), where the demonstrations' share falls as the agent region grows.
  double demo_fraction = 0.0;

  void Validate() const;  // throws StartupError naming the field
};

using core::Transition;
using core::TransitionBatch;
using ReplayKey = core::ReplayKey;
using ReplaySample = core::SampledBatch;

struct ReplayCounters {
  int64_t inserted = 0;              // agent transitions
  int64_t demos = 0;
  int64_t sampled = 0;               // items
  int64_t priority_updates = 0;      // applied
  int64_t stale_updates = 0;         // for overwritten or unknown slots: ignored
  int64_t rejected_priorities = 0;   // NaN, infinite, negative or over max_priority: ignored
};

// Prioritized replay with a permanent demonstration region and a FIFO agent
// region (DDPGfD). New items enter at the current max priority. All calls are
// serialised by one mutex, so one inserter, one sampler and one updater (and
// more) may run at once.
class PrioritizedReplay {
 public:
  explicit PrioritizedReplay(ReplayConfig config);

  // nullopt when the demonstration region is full.
  std::optional<ReplayKey> AddDemo(const Transition& t);
  // Overwrites the oldest agent item once the region is full.
  ReplayKey Add(const Transition& t);

  // batch_size items, stratified over [0, total) (or over the demonstrations
  // only); false when there is nothing to sample. With demo_fraction f > 0 and
  // both regions filled, round(f * batch_size) items (at least one of each)
  // come from the demonstrations and the rest from the agent region, each
  // stratified over its own region's mass. Then the importance weight is the
  // region's own, (N_r * P_r(i))^-beta with P_r(i) = p_i^alpha / sum_r: it
  // undoes the prioritization within the region but keeps the fixed share (a
  // weight over the mixture would, at beta = 1, cancel the share in the
  // expected gradient). `probabilities` holds each item's per-draw P(i).
  bool Sample(int batch_size, double beta, std::mt19937_64& rng, ReplaySample& out, bool demos_only = false);

  enum class UpdateResult { kApplied, kStale, kRejected };
  UpdateResult UpdatePriority(ReplayKey key, double priority);

  int64_t size() const;
  int64_t num_demos() const;
  double max_priority() const;
  ReplayCounters counters() const;
  // The priority p_i of every item held, with its key (persistence: a
  // snapshot is applied back through UpdatePriority after a restart).
  struct SlotPriority {
    ReplayKey key;
    double priority = 0;
  };
  std::vector<SlotPriority> PrioritySnapshot() const;
  // P(i) of the item in `slot` right now (tests and diagnostics).
  double Probability(int64_t slot) const;
  const ReplayConfig& config() const { return config_; }

 private:
  ReplayKey Write(int64_t slot, const Transition& t);
  void SetPriority(int64_t slot, double priority);
  void CopyOut(int64_t slot, int column, TransitionBatch& batch) const;
  void Prefetch(int64_t slot) const;  // the rows CopyOut will read
  // A stretch of the batch drawn from slots [first_slot, end_slot), whose
  // leaves sum to mass and start at mass_begin in the tree's prefix order.
  struct Stratum {
    int count = 0;
    double mass_begin = 0, mass = 0;
    int64_t first_slot = 0, end_slot = 0, n_items = 0;
  };

  ReplayConfig config_;
  mutable std::mutex mutex_;
  SumTree tree_;  // leaves hold p_i^alpha; demos in [0, demo_capacity)
  std::vector<int64_t> generation_;
  int64_t num_demos_ = 0;
  int64_t num_agent_ = 0;
  int64_t next_agent_ = 0;  // FIFO cursor within the agent region
  double max_priority_;
  int64_t writes_since_rebuild_ = 0;
  ReplayCounters counters_;
  // One column per slot (column-major: each item's rows are contiguous).
  core::TransitionBatch store_;
  std::vector<double> targets_;  // Sample() scratch
  std::vector<int64_t> slots_;
};

}  // namespace ddpgfd::replay
