#pragma once

#include <cstdint>

namespace ddpgfd::replay {

struct RateLimiterConfig {
  double replay_ratio = 40.0;  // learner updates (sampled batches) per agent transition; 0: no limit
  int64_t min_size = 1000;     // agent transitions before the first training sample
  double tolerance = 0.1;      // the measured ratio stays within replay_ratio * (1 +- tolerance)

  void Validate() const;  // throws StartupError naming the field
};

// Holds the replay ratio U / (I - min_size) (U training samples served, I
// agent transitions inserted) inside replay_ratio * [1 - tolerance, 1 + tolerance]:
// inserts wait while the learner is behind, samples wait while the actors are.
// While the band is narrower than one insert of n, an insert may undershoot
// the floor by max(0, ratio n - 2 ratio tol E) samples (E = I - min_size), so
// the two never both wait: that would need this slack + 1 < ratio (1 - tol) n
// - 2 ratio tol E + 1. The slack is gone once E >= n / (2 tol). Pure logic;
// the caller does the waiting. Not thread-safe.
class RateLimiter {
 public:
  explicit RateLimiter(RateLimiterConfig config) : config_(config) {}

  bool CanInsert(int64_t n) const;
  bool CanSample() const;
  void Inserted(int64_t n);
  void Sampled() { ++samples_; }
  // After a restart: `inserted` transitions are back from the log; the learner
  // is taken to be on the ratio (its own count died with the old process).
  void Restore(int64_t inserted);

  double ratio() const;  // measured U / (I - min_size); 0 before min_size
  int64_t inserted() const { return inserted_; }
  int64_t samples() const { return samples_; }
  const RateLimiterConfig& config() const { return config_; }

 private:
  double InsertSlack(int64_t n) const;

  RateLimiterConfig config_;
  int64_t inserted_ = 0;
  int64_t samples_ = 0;
};

}  // namespace ddpgfd::replay
