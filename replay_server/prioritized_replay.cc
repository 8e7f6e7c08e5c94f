#include "replay_server/prioritized_replay.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/error.h"

namespace ddpgfd::replay {

void ReplayConfig::Validate() const {
  if (obs_dim <= 0) throw StartupError("replay.obs_dim: must be > 0");
  if (act_dim <= 0) throw StartupError("replay.act_dim: must be > 0");
  if (capacity < 1) throw StartupError("replay.capacity: must be >= 1");
  if (capacity + demo_capacity > std::numeric_limits<int>::max()) {
    throw StartupError("replay.capacity: capacity + demo_capacity must be < 2^31 slots");
  }
  if (demo_capacity < 0) throw StartupError("replay.demo_capacity: must be >= 0");
  if (!(alpha >= 0.0 && alpha <= 1.0)) throw StartupError("replay.alpha: must be in [0, 1]");
  if (!(initial_priority > 0.0)) throw StartupError("replay.initial_priority: must be > 0");
  if (!(min_priority > 0.0)) throw StartupError("replay.min_priority: must be > 0");
  if (!(max_priority >= initial_priority)) throw StartupError("replay.max_priority: must be >= initial_priority");
  if (!(demo_fraction >= 0.0 && demo_fraction < 1.0)) throw StartupError("replay.demo_fraction: must be in [0, 1)");
}

PrioritizedReplay::PrioritizedReplay(ReplayConfig config)
    : config_((config.Validate(), config)),
      tree_(config_.demo_capacity + config_.capacity),
      generation_(static_cast<size_t>(config_.demo_capacity + config_.capacity), -1),
      max_priority_(config_.initial_priority) {
  store_.Resize(config_.obs_dim, config_.act_dim, static_cast<int>(config_.demo_capacity + config_.capacity));
}

ReplayKey PrioritizedReplay::Write(int64_t slot, const Transition& t) {
  const auto obs = static_cast<size_t>(config_.obs_dim), act = static_cast<size_t>(config_.act_dim);
  if (t.s.size() != obs || t.s_next.size() != obs || t.s_n.size() != obs || t.a.size() != act) {
    throw std::invalid_argument("replay: transition dimensions do not match the replay's");
  }
  const auto i = static_cast<size_t>(slot);
  store_.Set(static_cast<int>(slot), t);
  ++generation_[i];
  SetPriority(slot, max_priority_);  // new items at the current max priority
  return {slot, generation_[i]};
}

void PrioritizedReplay::SetPriority(int64_t slot, double priority) {
  tree_.Set(slot, std::pow(std::max(priority, config_.min_priority), config_.alpha));
  if (++writes_since_rebuild_ >= config_.rebuild_every) {
    tree_.Rebuild();  // incremental sums drift; recompute from the leaves
    writes_since_rebuild_ = 0;
  }
}

std::optional<ReplayKey> PrioritizedReplay::AddDemo(const Transition& t) {
  std::lock_guard lock(mutex_);
  if (num_demos_ >= config_.demo_capacity) return std::nullopt;
  const ReplayKey key = Write(num_demos_, t);
  ++num_demos_;
  ++counters_.demos;
  return key;
}

ReplayKey PrioritizedReplay::Add(const Transition& t) {
  std::lock_guard lock(mutex_);
  const ReplayKey key = Write(config_.demo_capacity + next_agent_, t);
  next_agent_ = (next_agent_ + 1) % config_.capacity;
  num_agent_ = std::min(num_agent_ + 1, config_.capacity);
  ++counters_.inserted;
  return key;
}

void PrioritizedReplay::CopyOut(int64_t slot, int column, core::TransitionBatch& batch) const {
  batch.CopyColumn(store_, static_cast<int>(slot), column);
}

void PrioritizedReplay::Prefetch(int64_t slot) const {
  const auto c = static_cast<Eigen::Index>(slot);
  const auto obs = static_cast<size_t>(config_.obs_dim);
  for (const nn::Matrix* m : {&store_.s, &store_.s_next, &store_.s_n}) {
    const float* column = m->col(c).data();
    for (size_t k = 0; k < obs; k += 16) __builtin_prefetch(column + k);  // 16 floats: one cache line
    __builtin_prefetch(column + obs - 1);
  }
  __builtin_prefetch(store_.a.col(c).data());
  for (const nn::Vector* v : {&store_.r, &store_.n_step_return, &store_.gamma_n, &store_.done, &store_.n_step_done}) {
    __builtin_prefetch(v->data() + c);
  }
  __builtin_prefetch(generation_.data() + slot);
}

bool PrioritizedReplay::Sample(int batch_size, double beta, std::mt19937_64& rng, ReplaySample& out,
                               bool demos_only) {
  std::lock_guard lock(mutex_);
  if (batch_size <= 0 || num_demos_ + num_agent_ == 0 || (demos_only && num_demos_ == 0)) return false;
  const double total = tree_.Total(), demo_mass = tree_.PrefixSum(num_demos_);
  const Stratum demos{batch_size, 0.0, demo_mass, 0, num_demos_, num_demos_};
  const Stratum all{batch_size, 0.0, total, 0, config_.demo_capacity + num_agent_, num_demos_ + num_agent_};
  Stratum strata[2];
  int n_strata = 1;
  if (demos_only) {
    strata[0] = demos;
  } else if (config_.demo_fraction > 0.0 && num_demos_ > 0 && num_agent_ > 0 && batch_size >= 2) {
    const int from_demos =
        std::clamp(static_cast<int>(std::lround(config_.demo_fraction * batch_size)), 1, batch_size - 1);
    strata[0] = demos;
    strata[0].count = from_demos;
    strata[1] = {batch_size - from_demos, demo_mass, total - demo_mass, config_.demo_capacity,
                 config_.demo_capacity + num_agent_, num_agent_};
    n_strata = 2;
  } else {
    strata[0] = all;
  }
  for (int k = 0; k < n_strata; ++k) {
    if (!(strata[k].mass > 0.0)) return false;
  }
  out.keys.resize(static_cast<size_t>(batch_size));
  out.probabilities.resize(static_cast<size_t>(batch_size));
  out.batch.Resize(config_.obs_dim, config_.act_dim, batch_size);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Stratified: one draw from each of `count` equal slices of the stratum's mass.
  targets_.resize(static_cast<size_t>(batch_size));
  slots_.resize(static_cast<size_t>(batch_size));
  for (int k = 0, i = 0; k < n_strata; ++k) {
    const Stratum& st = strata[k];
    const double segment = st.mass / st.count, last = st.mass_begin + st.mass * (1.0 - 1e-12);
    for (int j = 0; j < st.count; ++j, ++i) {
      targets_[static_cast<size_t>(i)] = std::min(st.mass_begin + (j + unit(rng)) * segment, last);
    }
  }
  tree_.FindBatch(targets_.data(), batch_size, slots_.data());
  double max_weight = 0.0;
  constexpr int kPrefetchAhead = 8;  // slots whose rows are being fetched while one is copied
  for (int i = 0; i < std::min(kPrefetchAhead, batch_size); ++i) Prefetch(slots_[static_cast<size_t>(i)]);
  for (int k = 0, i = 0; k < n_strata; ++k) {
    const Stratum& st = strata[k];
    const double share = static_cast<double>(st.count) / batch_size;
    for (int j = 0; j < st.count; ++j, ++i) {
      if (i + kPrefetchAhead < batch_size) Prefetch(slots_[static_cast<size_t>(i) + kPrefetchAhead]);
      // Rounding at a region's edge can land a target on the neighbour's slot.
      const int64_t slot = std::clamp(slots_[static_cast<size_t>(i)], st.first_slot, st.end_slot - 1);
      const double p = tree_.Get(slot) / st.mass;                              // P_r(i)
      const double w = std::pow(static_cast<double>(st.n_items) * p, -beta);  // (N_r P_r(i))^-beta
      max_weight = std::max(max_weight, w);
      out.keys[static_cast<size_t>(i)] = {slot, generation_[static_cast<size_t>(slot)]};
      out.probabilities[static_cast<size_t>(i)] = share * p;
      out.batch.weight[i] = static_cast<float>(w);
      CopyOut(slot, i, out.batch);
    }
  }
  out.batch.weight /= static_cast<float>(max_weight);  // normalised by the largest
  counters_.sampled += batch_size;
  return true;
}

PrioritizedReplay::UpdateResult PrioritizedReplay::UpdatePriority(ReplayKey key, double priority) {
  std::lock_guard lock(mutex_);
  if (!std::isfinite(priority) || priority < 0.0 || priority > config_.max_priority) {
    ++counters_.rejected_priorities;
    return UpdateResult::kRejected;
  }
  if (key.slot < 0 || key.slot >= static_cast<int64_t>(generation_.size()) ||
      generation_[static_cast<size_t>(key.slot)] != key.generation || key.generation < 0) {
    ++counters_.stale_updates;
    return UpdateResult::kStale;
  }
  SetPriority(key.slot, priority);
  max_priority_ = std::max(max_priority_, priority);
  ++counters_.priority_updates;
  return UpdateResult::kApplied;
}

int64_t PrioritizedReplay::size() const {
  std::lock_guard lock(mutex_);
  return num_demos_ + num_agent_;
}

int64_t PrioritizedReplay::num_demos() const {
  std::lock_guard lock(mutex_);
  return num_demos_;
}

double PrioritizedReplay::max_priority() const {
  std::lock_guard lock(mutex_);
  return max_priority_;
}

ReplayCounters PrioritizedReplay::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

std::vector<PrioritizedReplay::SlotPriority> PrioritizedReplay::PrioritySnapshot() const {
  std::lock_guard lock(mutex_);
  std::vector<SlotPriority> out;
  out.reserve(static_cast<size_t>(num_demos_ + num_agent_));
  auto add = [&](int64_t slot) {
    out.push_back({{slot, generation_[static_cast<size_t>(slot)]}, std::pow(tree_.Get(slot), 1.0 / config_.alpha)});
  };
  for (int64_t slot = 0; slot < num_demos_; ++slot) add(slot);
  for (int64_t i = 0; i < num_agent_; ++i) add(config_.demo_capacity + i);
  return out;
}

double PrioritizedReplay::Probability(int64_t slot) const {
  std::lock_guard lock(mutex_);
  return tree_.Total() > 0.0 ? tree_.Get(slot) / tree_.Total() : 0.0;
}

}  // namespace ddpgfd::replay
