// The thread tuner's decisions, driven by made-up timings (no clock, no
// threads): it times every candidate, skips the first unit after a switch,
// gives up a hopeless one early, keeps the fastest, watches it, and looks
// again after a wait that grows while the choice holds.
#include "nn/compute_thread_tuner.h"

#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <stdexcept>
#include <utility>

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
  EXPECT_TRUE(tuner.last_probe_medians().empty());
}

TEST(ComputeThreadTuner, KeepsOneThreadWhenTwoAreSlower) {
  // The training configuration on this machine: 1/5990 s on one thread, 1/2708 on two.
  ComputeThreadTuner tuner(2, Quick());
  double now = 0;
  const auto ran = Drive(tuner, 1000, [](int t, int) { return t == 1 ? 1.0 / 5990 : 1.0 / 2708; }, &now);
  // Unit 0 (not counted), units 1-5 timed at 1; unit 6 the warm-up at 2, 7-9
  // timed at 2 (2.2x slower than one thread: given up after three); then 1.
  for (int u = 0; u <= 5; ++u) EXPECT_EQ(ran[static_cast<size_t>(u)], 1) << u;
  for (int u = 6; u <= 9; ++u) EXPECT_EQ(ran[static_cast<size_t>(u)], 2) << u;
  for (size_t u = 10; u < ran.size(); ++u) EXPECT_EQ(ran[u], 1) << u;
  EXPECT_EQ(tuner.probes(), 1);
  EXPECT_EQ(tuner.threads(), 1);
  // What decided it: the median of each candidate's timed units.
  ASSERT_EQ(tuner.last_probe_medians().size(), 2u);
  EXPECT_DOUBLE_EQ(tuner.last_probe_medians()[0], 1.0 / 5990);
  EXPECT_DOUBLE_EQ(tuner.last_probe_medians()[1], 1.0 / 2708);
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

TEST(ComputeThreadTuner, ASlowFirstCandidateCostsAtMostProbeSeconds) {
  // One thread 500x slower (nothing to compare it with yet, so no giving up):
  // its probe stops once it has taken probe_seconds, not after probe_units.
  ComputeThreadTuner::Options o = Quick();
  o.probe_units = 1000;
  o.probe_seconds = 0.25;
  ComputeThreadTuner tuner(2, o);
  double now = 0;
  const auto ran = Drive(tuner, 5000, [](int t, int) { return t == 2 ? 0.0002 : 0.1; }, &now);
  int at_one = 0;
  for (int t : ran) at_one += t == 1;
  EXPECT_EQ(at_one, 4);  // the uncounted first unit and 3 timed units (0.3 s >= 0.25 s)
  EXPECT_EQ(tuner.threads(), 2);
}

TEST(ComputeThreadTuner, AHopelessCandidateIsGivenUpAfterThreeTimedUnits) {
  // Two threads 7x slower (beside a CPU hog), probe_units and probe_seconds
  // large: three timed units say enough; 2.5x slower is also over
  // give_up_factor 2, 1.5x is not (it is timed in full).
  for (const auto& [slowdown, expected_at_two] : {std::pair{7.0, 4}, std::pair{2.5, 4}, std::pair{1.5, 1 + 50}}) {
    ComputeThreadTuner::Options o = Quick();
    o.probe_units = 50;
    o.probe_seconds = 100.0;
    ComputeThreadTuner tuner(2, o);
    double now = 0;
    const double at_two_s = slowdown * 0.001;  // a copy: clang (C++17) cannot capture a structured binding
    const auto ran = Drive(tuner, 500, [&](int t, int) { return t == 1 ? 0.001 : at_two_s; }, &now);
    int at_two = 0;
    for (int t : ran) at_two += t == 2;
    EXPECT_EQ(at_two, expected_at_two) << slowdown;
    EXPECT_EQ(tuner.threads(), 1);
  }
}

TEST(ComputeThreadTuner, TheChosenCountSlowingDownStartsAProbeAtOnce) {
  // Two threads are faster until a neighbour starts at t = 30 s; then they
  // are 10x slower. The watch (windows of probe_units = 5) sees it within
  // two windows, long before the next timed probe (wait 20 s by then).
  ComputeThreadTuner tuner(2, Quick());
  double now = 0;
  double switched_at = -1;
  int at_two_after = 0;
  while (now < 40.0) {
    const int t = tuner.threads();
    const bool busy = now >= 30.0;
    if (busy && t == 2) ++at_two_after;
    const double s = t == 1 ? 0.01 : (busy ? 0.05 : 0.005);
    now += s;
    tuner.Observe(s, now);
    if (busy && tuner.threads() == 1 && switched_at < 0) switched_at = now;
  }
  // At most two windows at two threads (one partly before 30 s), then the
  // probe's warm-up and three timed units at two; the rest at one.
  EXPECT_LE(at_two_after, 2 * 5 + 1 + 3);
  EXPECT_GT(switched_at, 30.0);
  EXPECT_LT(switched_at, 31.0);
  EXPECT_EQ(tuner.threads(), 1);
}

TEST(ComputeThreadTuner, AConfirmedChoiceIsProbedLessOftenAChangeResetsTheWait) {
  // Constant costs: probes at 0, then waits 10, 20, 40, 80, 80, ... s.
  ComputeThreadTuner tuner(2, Quick());
  double now = 0;
  std::vector<double> waits;
  int64_t seen = 0;
  while (now < 1000.0) {
    const int t = tuner.threads();
    const double s = t == 1 ? 0.01 : 0.005;
    now += s;
    tuner.Observe(s, now);
    if (tuner.probes() != seen) {
      seen = tuner.probes();
      waits.push_back(tuner.wait_seconds());
    }
  }
  ASSERT_GE(waits.size(), 5u);
  EXPECT_EQ(waits[0], 10.0);
  EXPECT_EQ(waits[1], 20.0);
  EXPECT_EQ(waits[2], 40.0);
  EXPECT_EQ(waits[3], 80.0);
  EXPECT_EQ(waits[4], 80.0);
  // 1000 s = 10 + 20 + 40 + 80 k: 5 + 11 probes, not the 100 of a fixed 10 s.
  EXPECT_GE(tuner.probes(), 14);
  EXPECT_LE(tuner.probes(), 17);

  // The neighbour leaves at 25 s: one thread had been chosen at 0 and 10 s
  // (wait 20 s then), so the probe at ~30 s finds two faster and the wait
  // starts again at 10 s.
  ComputeThreadTuner other(2, Quick());
  now = 0;
  std::map<int, int> late;
  while (now < 60.0) {
    const int t = other.threads();
    if (now > 31.0) late[t]++;
    const double s = now < 25.0 ? (t == 1 ? 0.01 : 0.05) : (t == 1 ? 0.01 : 0.005);
    now += s;
    other.Observe(s, now);
  }
  EXPECT_GT(late[2], 10 * late[1]);
  EXPECT_EQ(other.threads(), 2);
}

}  // namespace
}  // namespace ddpgfd::nn
