// The rate limiter: the replay ratio it holds on average whichever side is the
// bottleneck, the tolerance band around it, and that it never holds both sides.
#include "replay_server/rate_limiter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>

namespace ddpgfd::replay {
namespace {

constexpr int64_t kLargestBatch = 64;  // the actor's batches: 1..64 transitions

// A discrete-event run: each step the actor offers its pending batch once (it
// keeps it until it is taken, like a batch waiting at the server), then the
// learner tries `samples_per_step` samples. Every state is checked on the way.
class Traffic {
 public:
  Traffic(RateLimiterConfig config, uint64_t seed) : limiter_(config), rng_(seed) { Draw(); }

  void Step(int samples_per_step) {
    Check();
    if (limiter_.CanInsert(pending_)) {
      limiter_.Inserted(pending_);
      ++inserts_;
      Draw();
    } else {
      ++insert_waits_;
    }
    for (int k = 0; k < samples_per_step; ++k) {
      Check();
      if (limiter_.CanSample()) {
        limiter_.Sampled();
      } else {
        ++sample_waits_;
      }
    }
    Check();
    if (Effective() > 0) {
      error_sum_ += Error();
      ++error_steps_;
    }
  }
  void StepUntil(int64_t effective, int samples_per_step) {
    while (Effective() < effective) Step(samples_per_step);
  }

  const RateLimiter& limiter() const { return limiter_; }
  int64_t Effective() const { return limiter_.inserted() - limiter_.config().min_size; }
  double Error() const {  // U - r E
    return static_cast<double>(limiter_.samples()) - limiter_.config().replay_ratio * static_cast<double>(Effective());
  }
  double mean_error() const { return error_steps_ > 0 ? error_sum_ / static_cast<double>(error_steps_) : 0.0; }
  int64_t inserts() const { return inserts_; }
  int64_t insert_waits() const { return insert_waits_; }
  int64_t sample_waits() const { return sample_waits_; }
  int64_t both_held() const { return both_held_; }
  int64_t band_breaks() const { return band_breaks_; }
  int64_t error_breaks() const { return error_breaks_; }

 private:
  void Draw() { pending_ = std::uniform_int_distribution<int64_t>(1, kLargestBatch)(rng_); }

  // The header's invariants, for a run where every insert and sample asked first.
  void Check() {
    if (!limiter_.CanInsert(pending_) && !limiter_.CanSample()) ++both_held_;
    const int64_t e = Effective();
    if (e < 0) return;
    const RateLimiterConfig& c = limiter_.config();
    const double r = c.replay_ratio;
    const auto u = static_cast<double>(limiter_.samples());
    const auto ed = static_cast<double>(e);
    // The ceiling always (up to the one sample that crosses it), the floor once
    // E >= n / tol for every batch size n.
    if (u > r * (1.0 + c.tolerance) * ed + 1.0 + 1e-9) ++band_breaks_;
    if (ed >= static_cast<double>(kLargestBatch) / c.tolerance && u < r * (1.0 - c.tolerance) * ed - 1e-9) {
      ++band_breaks_;
    }
    // The error itself: -r m <= U - r E <= r m / 2 + 1, m the largest batch.
    const double m = static_cast<double>(kLargestBatch);
    if (Error() < -r * m - 1e-9 || Error() > r * m / 2.0 + 1.0 + 1e-9) ++error_breaks_;
  }

  RateLimiter limiter_;
  std::mt19937_64 rng_;
  int64_t pending_ = 0;
  double error_sum_ = 0.0;
  int64_t error_steps_ = 0;
  int64_t inserts_ = 0;
  int64_t insert_waits_ = 0;
  int64_t sample_waits_ = 0;
  int64_t both_held_ = 0;
  int64_t band_breaks_ = 0;
  int64_t error_breaks_ = 0;
};

// The learner is the bottleneck: the ratio asks for 10 x 32.5 = 325 samples
// per batch on average and the learner gets 50 per step, so the actor is held
// most steps. A limiter that lets the actor on at the band's floor settles at
// 10 x 0.9; the ratio has to end at 10 (the bounded error: within 10 x 64 of
// 2,000,000 samples, 0.03%).
TEST(RateLimiter, HoldsTheRatioOnAverageWhenTheLearnerIsTheBottleneck) {
  const RateLimiterConfig config{/*replay_ratio=*/10.0, /*min_size=*/1000, /*tolerance=*/0.1};
  Traffic run(config, /*seed=*/11);
  constexpr int kSamplesPerStep = 50;
  run.StepUntil(200'000, kSamplesPerStep);
  EXPECT_NEAR(run.limiter().ratio(), 10.0, 0.02 * 10.0);
  EXPECT_GT(run.insert_waits(), 2 * run.inserts());  // learner-bound indeed: ~5.5 waits a batch
  EXPECT_EQ(run.both_held(), 0);
  EXPECT_EQ(run.band_breaks(), 0);
  EXPECT_EQ(run.error_breaks(), 0);
  // The error swings from -r n / 2 to r n / 2 around each batch n; taken each
  // step (after the learner's 50) it averages about half a step's samples, far
  // inside half a mean batch (162 samples).
  EXPECT_GT(run.mean_error(), -10.0 * 32.5 / 2.0);
  EXPECT_LT(run.mean_error(), 10.0 * 32.5 / 2.0);
}

// The actors are the bottleneck: the learner gets 2,000 sample attempts a
// step, more than the most the limiter can owe it (r m + r m / 2 = 960), so it
// catches up every step and the actor never waits. A limiter that lets the
// learner on to the band's ceiling settles at 10 x 1.1; the ratio has to end at
// 10 (the error is then at the ceiling, r m / 2 = 320 samples: 0.016%).
TEST(RateLimiter, HoldsTheRatioOnAverageWhenTheActorsAreTheBottleneck) {
  const RateLimiterConfig config{10.0, 1000, 0.1};
  Traffic run(config, /*seed=*/12);
  run.StepUntil(200'000, /*samples_per_step=*/2000);
  EXPECT_NEAR(run.limiter().ratio(), 10.0, 0.02 * 10.0);
  EXPECT_EQ(run.insert_waits(), 0);  // actor-bound indeed
  EXPECT_GT(run.sample_waits(), run.inserts());
  EXPECT_EQ(run.both_held(), 0);
  EXPECT_EQ(run.band_breaks(), 0);
  EXPECT_EQ(run.error_breaks(), 0);
}

// The bottleneck changes every 20,000 transitions. Each phase's own ratio (its
// samples over its transitions) is on the setting too: the error stays within
// r m + r m / 2 = 960 samples across a switch, 0.5% of a phase's 200,000. A
// limiter sitting at the band's edges would swing by 2 tol of the whole run's
// samples at each switch.
TEST(RateLimiter, EachPhaseHoldsTheRatioWhenTheBottleneckMoves) {
  const RateLimiterConfig config{10.0, 1000, 0.1};
  Traffic run(config, /*seed=*/13);
  run.StepUntil(20'000, 50);  // past the start-up
  for (int phase = 0; phase < 8; ++phase) {
    const int64_t e0 = run.Effective();
    const int64_t u0 = run.limiter().samples();
    run.StepUntil(e0 + 20'000, phase % 2 == 0 ? 2000 : 50);
    const double phase_ratio =
        static_cast<double>(run.limiter().samples() - u0) / static_cast<double>(run.Effective() - e0);
    EXPECT_NEAR(phase_ratio, 10.0, 0.02 * 10.0) << "phase " << phase;
  }
  EXPECT_EQ(run.both_held(), 0);
  EXPECT_EQ(run.band_breaks(), 0);
  EXPECT_EQ(run.error_breaks(), 0);
}

// For every state a run can reach and every batch size one of the two may go:
// random interleavings of tries, random sizes (now and then one larger than any
// before, now and then an insert that did not ask, like a robot actor's), over
// ratios, tolerances and start-up sizes from the extremes of the config.
TEST(RateLimiter, NeverHoldsBothSides) {
  std::mt19937_64 rng(5);
  for (const double ratio : {0.01, 0.5, 1.0, 3.7, 40.0, 1000.0}) {
    for (const double tolerance : {0.001, 0.1, 0.5, 0.999}) {
      for (const int64_t min_size : {int64_t{1}, int64_t{100}}) {
        RateLimiter limiter({ratio, min_size, tolerance});
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        const double insert_share = unit(rng);  // how often the actor gets a try
        for (int step = 0; step < 20'000; ++step) {
          const double kind = unit(rng);
          int64_t n = std::uniform_int_distribution<int64_t>(1, kLargestBatch)(rng);
          if (kind < 0.002) n = std::uniform_int_distribution<int64_t>(65, 5000)(rng);
          for (const int64_t asked : {n, int64_t{1}, int64_t{5000}}) {
            ASSERT_TRUE(limiter.CanInsert(asked) || limiter.CanSample())
                << "ratio " << ratio << " tolerance " << tolerance << " min_size " << min_size << " step " << step
                << " n " << asked << " inserted " << limiter.inserted() << " samples " << limiter.samples();
          }
          if (kind < 0.01) {
            limiter.Inserted(n);  // never_wait: stored without asking
          } else if (unit(rng) < insert_share) {
            if (limiter.CanInsert(n)) limiter.Inserted(n);
          } else if (limiter.CanSample()) {
            limiter.Sampled();
          }
        }
      }
    }
  }
}

TEST(RateLimiter, HoldsTheRatioAgainstAFastInserter) {
  RateLimiter limiter({/*replay_ratio=*/40.0, /*min_size=*/100, /*tolerance=*/0.1});
  EXPECT_FALSE(limiter.CanSample());  // under min_size
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int64_t> episode(5, 30);
  // An inserter that always inserts when allowed, a sampler that takes one
  // sample per round: the ratio must settle inside the band, never deadlock.
  for (int round = 0; round < 400'000; ++round) {
    const int64_t n = episode(rng);
    const bool inserted = limiter.CanInsert(n);
    if (inserted) limiter.Inserted(n);
    const bool sampled = limiter.CanSample();
    if (sampled) limiter.Sampled();
    ASSERT_TRUE(inserted || sampled) << "both held at round " << round;
  }
  EXPECT_GT(limiter.inserted(), 5000);
  EXPECT_NEAR(limiter.ratio(), 40.0, 4.0);
}

TEST(RateLimiter, HoldsTheSamplerAgainstSlowActors) {
  RateLimiter limiter({10.0, 50, 0.1});
  limiter.Inserted(150);  // 100 past min_size: at most ~1100 samples
  int64_t samples = 0;
  while (limiter.CanSample() && samples < 100'000) {
    limiter.Sampled();
    ++samples;
  }
  EXPECT_GE(samples, 1000);
  EXPECT_LE(samples, 1200);
  EXPECT_FALSE(limiter.CanSample());
  EXPECT_TRUE(limiter.CanInsert(20));
}

// A restarted server takes the learner to be on the ratio (error 0): the next
// batch of 30 goes once the learner is half of it, 600 samples, ahead.
TEST(RateLimiter, RestoreStartsOnTheRatio) {
  RateLimiter limiter({40.0, 1000, 0.1});
  for (int i = 0; i < 200; ++i) limiter.Inserted(30);  // the log, read back
  limiter.Restore(limiter.inserted());
  EXPECT_EQ(limiter.samples(), 40 * 5000);
  EXPECT_DOUBLE_EQ(limiter.ratio(), 40.0);
  for (int i = 0; i < 600; ++i) {
    ASSERT_FALSE(limiter.CanInsert(30)) << i;
    ASSERT_TRUE(limiter.CanSample()) << i;
    limiter.Sampled();
  }
  EXPECT_TRUE(limiter.CanInsert(30));
}

TEST(RateLimiter, ZeroRatioNeverHolds) {
  RateLimiter limiter({0.0, 10, 0.1});
  limiter.Inserted(10);
  for (int i = 0; i < 1000; ++i) limiter.Sampled();
  EXPECT_TRUE(limiter.CanInsert(1'000'000));
  EXPECT_TRUE(limiter.CanSample());
}

}  // namespace
}  // namespace ddpgfd::replay
