#pragma once

#include <cstdint>

namespace ddpgfd::replay {

struct RateLimiterConfig {
  double replay_ratio = 40.0;  // learner updates (sampled batches) per agent transition; 0: no limit
  int64_t min_size = 1000;     // agent transitions before the first training sample
  double tolerance = 0.1;      // the measured ratio stays within replay_ratio * (1 +- tolerance)

  void Validate() const;  // throws StartupError naming the field
};

// Holds the replay ratio U / E (U training samples served, E = I - min_size of
// the I agent transitions inserted) at r = replay_ratio on average, whichever
// side is the bottleneck, and inside r (1 +- tolerance) past the start-up. It
// steers the error e = U - r E, not the ratio: a limiter that lets the waiting
// side on at the edge of a band settles at that edge (r (1 - tol) when the
// learner is the bottleneck, r (1 + tol) when the actors are). With m the
// largest insert so far and E >= 0:
//   ceiling C = min(r m / 2, r tol E);   a sample may go while e <= C;
//   an insert of n may go once e >= r n / 2, or once no sample may (e > C).
// Learner-bound, an insert of n goes at e = r n / 2 and leaves -r n / 2: e swings
// about 0. Actor-bound, the learner takes e up to C, an insert takes r n off.
// Bounds, for every state reached by inserts and samples that asked first:
// - an insert starts from e >= 0 (r n / 2 >= 0, C >= 0), so it leaves U >= r E
//   (E before it; the first one past min_size too, from U = 0, E < 0): e >= -r n;
// - a sample starts from e <= C <= r m / 2: e <= r m / 2 + 1.
// So -r m <= e <= r m / 2 + 1: the achieved ratio is r within (r m + 1) / E, the
// error never grows with E.
// The band: U <= r (1 + tol) E + 1 always (C <= r tol E); U >= r E before an
// insert of n is U >= r (1 - tol) E' after it (E' = E + n) once E' >= n / tol.
// Until then (the start-up, the band narrower than one insert) an insert may
// undershoot the floor, by at most r ((1 - tol) n - tol E).
// Never both wait, in any state (inserts that did not ask, like a robot actor's
// or the log's at a restart, included) and for any n: an insert waits only while
// a sample may go, by the rule itself, so no rounding can open a gap between the
// two. Before min_size inserts always go (no one samples). Pure logic; the caller
// does the waiting. Not thread-safe.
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
  int64_t largest_insert() const { return largest_insert_; }
  const RateLimiterConfig& config() const { return config_; }

 private:
  double Error() const;    // e = U - r E
  double Ceiling() const;  // C = min(r m / 2, r tol E)

  RateLimiterConfig config_;
  int64_t inserted_ = 0;
  int64_t samples_ = 0;
  int64_t largest_insert_ = 0;  // m
};

}  // namespace ddpgfd::replay
