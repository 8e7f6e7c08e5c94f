// The thread tuner's decisions, driven by made-up timings (no clock, no
// threads): it times every candidate, skips the first unit after a switch,
// keeps the fastest, and looks again after run_seconds.
#include "nn/compute_thread_tuner.h"

#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <stdexcept>

namespace ddpgfd::nn {
namespace {

// Feeds the tuner units whose duration is cost(threads, unit index); returns
// the thread count each unit ran with.
std::vector<int> Drive(ComputeThreadTuner& tuner, int units, const std::function<double(int, int)>& cost, double* now) {
  std::vector<int> ran;
  for (int u = 0; u < units; ++u) {
    const int t = tuner.threads();
    ran.push_back(t);
    const double s = cost(t, u);
    *now += s;
    tuner.Observe(s, *now);
  }
  return ran;
}

ComputeThreadTuner::Options Quick() {
  ComputeThreadTuner::Options o;
  o.probe_units = 5;
  o.probe_seconds = 1.0;
  o.run_seconds = 10.0;
  return o;
}

TEST(ComputeThreadTuner, CandidatesArePowersOfTwoUpToTheMaximum) {
  EXPECT_EQ(ComputeThreadTuner(1).candidates(), (std::vector<int>{1}));
  EXPECT_EQ(ComputeThreadTuner(2).candidates(), (std::vector<int>{1, 2}));
  EXPECT_EQ(ComputeThreadTuner(6).candidates(), (std::vector<int>{1, 2, 4, 6}));
  EXPECT_EQ(ComputeThreadTuner(8).candidates(), (std::vector<int>{1, 2, 4, 8}));
  EXPECT_THROW(ComputeThreadTuner(0), std::invalid_argument);
  ComputeThreadTuner::Options bad;
  bad.probe_units = 0;
  EXPECT_THROW(ComputeThreadTuner(2, bad), std::invalid_argument);
}

TEST(ComputeThreadTuner, OneThreadNeverProbes) {
  ComputeThreadTuner tuner(1, Quick());
  double now = 0;
  const auto ran = Drive(tuner, 100, [](int, int) { return 1.0; }, &now);
  for (int t : ran) EXPECT_EQ(t, 1);
  EXPECT_EQ(tuner.probes(), 0);
}

TEST(ComputeThreadTuner, KeepsOneThreadWhenTwoAreSlower) {
  // The training configuration on this machine: 1/5990 s on one thread, 1/2708 on two.
  ComputeThreadTuner tuner(2, Quick());
  double now = 0;
  const auto ran = Drive(tuner, 1000, [](int t, int) { return t == 1 ? 1.0 / 5990 : 1.0 / 2708; }, &now);
  // Unit 0 (not counted), units 1-5 timed at 1; unit 6 the warm-up at 2, 7-11 timed at 2; then 1.
  for (int u = 0; u <= 5; ++u) EXPECT_EQ(ran[static_cast<size_t>(u)], 1) << u;
  for (int u = 6; u <= 11; ++u) EXPECT_EQ(ran[static_cast<size_t>(u)], 2) << u;
  for (size_t u = 12; u < ran.size(); ++u) EXPECT_EQ(ran[u], 1) << u;
  EXPECT_EQ(tuner.probes(), 1);
  EXPECT_EQ(tuner.threads(), 1);
}

TEST(ComputeThreadTuner, TakesTwoThreadsWhenTheyAreFaster) {
  ComputeThreadTuner tuner(2, Quick());
  double now = 0;
  const auto ran = Drive(tuner, 100, [](int t, int) { return t == 1 ? 0.016 : 0.009; }, &now);
  EXPECT_EQ(ran.back(), 2);
  int at_one = 0;
  for (int t : ran) at_one += t == 1;
  EXPECT_EQ(at_one, 6);  // the uncounted first unit and five timed ones
}

TEST(ComputeThreadTuner, TheMedianIgnoresAStallAndTheWarmUpIsNotCounted) {
  // Two threads are faster, but the first unit after switching to them is 100x
  // slower (the pool starting) and one timed unit stalls (a compile on the
  // other core): neither may decide.
  ComputeThreadTuner tuner(2, Quick());
  double now = 0;
  Drive(tuner, 40,
        [](int t, int u) {
          if (t == 1) return 0.010;
          if (u == 6) return 1.0;   // warm-up
          if (u == 8) return 0.5;   // one stall
          return 0.006;
        },
        &now);
  EXPECT_EQ(tuner.threads(), 2);
}

TEST(ComputeThreadTuner, ASlowCandidateCostsAtMostProbeSeconds) {
  // Two threads 500x slower (a busy second core): the probe of two stops once
  // it has taken probe_seconds, not after probe_units.
  ComputeThreadTuner::Options o = Quick();
  o.probe_units = 1000;
  o.probe_seconds = 0.25;
  ComputeThreadTuner tuner(2, o);
  double now = 0;
  const auto ran = Drive(tuner, 5000, [](int t, int) { return t == 1 ? 0.0002 : 0.1; }, &now);
  int at_two = 0;
  for (int t : ran) at_two += t == 2;
  EXPECT_EQ(at_two, 4);  // the warm-up and 3 timed units (0.3 s >= 0.25 s)
  EXPECT_EQ(tuner.threads(), 1);
}

TEST(ComputeThreadTuner, LooksAgainAfterRunSecondsAndFollowsAChange) {
  // Two threads are faster until a neighbour starts at t = 30 s; then one is.
  ComputeThreadTuner tuner(2, Quick());
  double now = 0;
  auto cost = [&now](int t, int) {
    const bool busy = now >= 30.0;
    if (t == 1) return 0.01;
    return busy ? 0.05 : 0.005;
  };
  std::map<int, int> before, after;
  for (int u = 0; u < 20000 && now < 60.0; ++u) {
    const int t = tuner.threads();
    (now < 30.0 ? before : after)[t]++;
    const double s = cost(t, u);
    now += s;
    tuner.Observe(s, now);
  }
  EXPECT_GT(before[2], 10 * before[1]);
  EXPECT_GT(after[1], 10 * after[2]);
  EXPECT_EQ(tuner.threads(), 1);
  EXPECT_GE(tuner.probes(), 5);  // every 10 s of running
}

}  // namespace
}  // namespace ddpgfd::nn
