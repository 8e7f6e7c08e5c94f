// Prioritized replay: sampling follows p^alpha (chi-square), IS weights are
// exact, demonstrations are never evicted, stale updates are ignored.
#include "replay_server/prioritized_replay.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "common/error.h"
#include "replay_server/sum_tree.h"

namespace ddpgfd::replay {
namespace {

Transition Make(float tag, bool demo = false) {
  Transition t;
  t.s = {tag, 0};
  t.a = {tag};
  t.s_next = {tag, 1};
  t.s_n = {tag, 2};
  t.r = tag;
  t.is_demo = demo;
  return t;
}

ReplayConfig Config(int64_t capacity, int64_t demo_capacity, double alpha) {
  ReplayConfig c;
  c.obs_dim = 2;
  c.act_dim = 1;
  c.capacity = capacity;
  c.demo_capacity = demo_capacity;
  c.alpha = alpha;
  return c;
}

TEST(SumTree, PrefixSumsAndSearch) {
  SumTree tree(5);
  const double v[] = {1, 0, 3, 2, 4};
  for (int i = 0; i < 5; ++i) tree.Set(i, v[i]);
  EXPECT_DOUBLE_EQ(tree.Total(), 10);
  EXPECT_DOUBLE_EQ(tree.PrefixSum(3), 4);
  EXPECT_EQ(tree.Find(0.5), 0);
  EXPECT_EQ(tree.Find(1.0), 2);  // leaf 1 is empty and skipped
  EXPECT_EQ(tree.Find(5.99), 3);
  EXPECT_EQ(tree.Find(9.99), 4);
  EXPECT_EQ(tree.Find(1e9), 4);  // clamped into range
  for (int i = 0; i < 100000; ++i) tree.Set(i % 5, v[i % 5] + 1e-7 * (i % 3));
  tree.Rebuild();
  double sum = 0;
  for (int i = 0; i < 5; ++i) sum += tree.Get(i);
  EXPECT_DOUBLE_EQ(tree.Total(), sum);
}

TEST(SumTree, BatchSearchAgreesWithSingleSearch) {
  SumTree tree(1000);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) tree.Set(i, i % 7 == 0 ? 0.0 : u(rng));  // some empty leaves
  std::vector<double> targets, scratch;
  for (int i = 0; i < 300; ++i) targets.push_back(u(rng) * tree.Total());
  targets.push_back(-1.0);                // clamped to 0
  targets.push_back(tree.Total() * 2.0);  // past the end
  targets.push_back(0.0);
  scratch = targets;
  std::vector<int64_t> found(targets.size());
  tree.FindBatch(scratch.data(), static_cast<int>(targets.size()), found.data());
  for (size_t i = 0; i < targets.size(); ++i) {
    EXPECT_EQ(found[i], tree.Find(targets[i])) << "target " << targets[i];
    EXPECT_GT(tree.Get(found[i]), 0.0);
  }
}

// Chi-square goodness of fit of sample counts against P(i) = p_i^alpha / sum.
class SamplingDistributionTest : public ::testing::TestWithParam<double> {};

TEST_P(SamplingDistributionTest, MatchesPAlphaByChiSquare) {
  const double alpha = GetParam();
  PrioritizedReplay replay(Config(16, 0, alpha));
  std::vector<double> priority(16);
  for (int i = 0; i < 16; ++i) {
    const ReplayKey key = replay.Add(Make(static_cast<float>(i)));
    priority[static_cast<size_t>(i)] = 0.1 + 0.5 * i;  // spread over 0.1 .. 7.6
    ASSERT_EQ(replay.UpdatePriority(key, priority[static_cast<size_t>(i)]), PrioritizedReplay::UpdateResult::kApplied);
  }
  double norm = 0;
  for (double p : priority) norm += std::pow(p, alpha);
  std::mt19937_64 rng(1234);
  std::vector<int64_t> counts(16, 0);
  ReplaySample sample;
  const int batches = 2000, batch = 64;
  for (int b = 0; b < batches; ++b) {
    ASSERT_TRUE(replay.Sample(batch, 1.0, rng, sample));
    for (const auto& key : sample.keys) ++counts[static_cast<size_t>(key.slot)];
  }
  const double n = static_cast<double>(batches) * batch;
  double chi2 = 0;
  for (int i = 0; i < 16; ++i) {
    const double expected = n * std::pow(priority[static_cast<size_t>(i)], alpha) / norm;
    chi2 += std::pow(static_cast<double>(counts[static_cast<size_t>(i)]) - expected, 2) / expected;
    EXPECT_NEAR(replay.Probability(i), std::pow(priority[static_cast<size_t>(i)], alpha) / norm, 1e-9);
  }
  // 15 degrees of freedom: P(chi2 > 37.7) = 0.001. Stratified sampling is
  // less variable than multinomial, so a correct sampler sits far below.
  EXPECT_LT(chi2, 37.7) << "alpha " << alpha;
}

INSTANTIATE_TEST_SUITE_P(Alphas, SamplingDistributionTest, ::testing::Values(0.0, 0.3, 1.0));

TEST(PrioritizedReplay, ImportanceWeightsAreExact) {
  PrioritizedReplay replay(Config(4, 0, 1.0));
  const double p[] = {1, 2, 3, 4};
  for (int i = 0; i < 4; ++i) replay.UpdatePriority(replay.Add(Make(static_cast<float>(i))), p[i]);
  std::mt19937_64 rng(3);
  ReplaySample s;
  ASSERT_TRUE(replay.Sample(64, 1.0, rng, s));
  double max_w = 0;
  std::vector<double> w(64);
  for (size_t i = 0; i < 64; ++i) {
    const double prob = p[s.keys[i].slot] / 10.0;
    EXPECT_NEAR(s.probabilities[i], prob, 1e-12);
    w[i] = std::pow(4 * prob, -1.0);  // (N P(i))^-beta, beta = 1
    max_w = std::max(max_w, w[i]);
  }
  for (size_t i = 0; i < 64; ++i) {
    EXPECT_NEAR(s.batch.weight[static_cast<Eigen::Index>(i)], w[i] / max_w, 1e-6);
    EXPECT_FLOAT_EQ(s.batch.r[static_cast<Eigen::Index>(i)], static_cast<float>(s.keys[i].slot));  // data travels with its key
  }
  ASSERT_TRUE(replay.Sample(8, 0.0, rng, s));  // beta 0: no correction
  for (int i = 0; i < 8; ++i) EXPECT_FLOAT_EQ(s.batch.weight[i], 1.0f);
}

// demo_fraction (RLPD's fixed share): the counts per region are fixed, and the
// weights undo the priorities within a region only.
ReplayConfig WithDemoFraction(ReplayConfig c, double f) {
  c.demo_fraction = f;
  return c;
}

TEST(DemoFraction, EveryBatchTakesItsShareFromEachRegionWhateverTheirSizes) {
  // 10 demonstrations against 990 agent items, all at priority 1: one draw
  // over both gives the demonstrations 1% of a batch; f = 0.5 gives 32 of 64.
  PrioritizedReplay replay(WithDemoFraction(Config(990, 10, 0.3), 0.5));
  for (int d = 0; d < 10; ++d) ASSERT_TRUE(replay.AddDemo(Make(1000.0f + static_cast<float>(d), true)));
  for (int i = 0; i < 990; ++i) replay.Add(Make(static_cast<float>(i)));
  std::mt19937_64 rng(7);
  ReplaySample s;
  for (int b = 0; b < 20; ++b) {
    ASSERT_TRUE(replay.Sample(64, 1.0, rng, s));
    int demos = 0;
    std::set<int64_t> demo_slots;
    for (int i = 0; i < 64; ++i) {
      const bool demo = s.batch.is_demo[i] == 1.0f;
      demos += demo;
      EXPECT_EQ(demo, s.keys[static_cast<size_t>(i)].slot < 10);
      EXPECT_EQ(demo, s.batch.r[i] >= 1000.0f);  // the data travels with its key
      if (demo) demo_slots.insert(s.keys[static_cast<size_t>(i)].slot);
      // Equal priorities within each region: every weight is 1, where one
      // weight over the mixture would give the demonstrations
      // (1000 * 0.5 / 10)^-1 / (1000 * 0.5 / 990)^-1 = 1/99 of the agent's.
      EXPECT_FLOAT_EQ(s.batch.weight[i], 1.0f);
      EXPECT_NEAR(s.probabilities[static_cast<size_t>(i)], demo ? 0.5 / 10 : 0.5 / 990, 1e-12);
    }
    EXPECT_EQ(demos, 32);
    EXPECT_EQ(demo_slots.size(), 10u);  // stratified: 32 draws over 10 equal demos reach all
  }
  ASSERT_TRUE(replay.Sample(5, 1.0, rng, s));  // lround(2.5) = 3 from the demonstrations
  int demos = 0;
  for (int i = 0; i < 5; ++i) demos += s.batch.is_demo[i] == 1.0f;
  EXPECT_EQ(demos, 3);
  ASSERT_TRUE(replay.Sample(64, 1.0, rng, s, /*demos_only=*/true));  // pre-training: demonstrations only
  for (int i = 0; i < 64; ++i) EXPECT_FLOAT_EQ(s.batch.is_demo[i], 1.0f);
}

TEST(DemoFraction, WeightsArePerRegionAndDrawsFollowThePriorityWithinIt) {
  // alpha 1. Demonstrations at p = 1 and 3: P_D = 1/4, 3/4, N_D = 2, so
  // w = (2/4)^-1 = 2 and (6/4)^-1 = 2/3. Agent items at p = 1 and 1: w = 1.
  // Normalised by the largest (2): 1, 1/3, 1/2, 1/2.
  PrioritizedReplay replay(WithDemoFraction(Config(2, 2, 1.0), 0.5));
  const ReplayKey d1 = *replay.AddDemo(Make(1000, true)), d3 = *replay.AddDemo(Make(1001, true));
  replay.UpdatePriority(d1, 1.0);
  replay.UpdatePriority(d3, 3.0);
  replay.UpdatePriority(replay.Add(Make(0)), 1.0);
  replay.UpdatePriority(replay.Add(Make(1)), 1.0);
  std::mt19937_64 rng(9);
  ReplaySample s;
  int64_t count_d1 = 0, count_d3 = 0, count_agent = 0;
  bool saw_d1 = false;
  for (int b = 0; b < 2000; ++b) {
    ASSERT_TRUE(replay.Sample(8, 1.0, rng, s));
    for (int i = 0; i < 8; ++i) {
      const int64_t slot = s.keys[static_cast<size_t>(i)].slot;
      const float w = s.batch.weight[i];
      const double prob = s.probabilities[static_cast<size_t>(i)];
      if (slot == d1.slot) {
        ++count_d1, saw_d1 = true;
        EXPECT_FLOAT_EQ(w, 1.0f);
        EXPECT_NEAR(prob, 0.5 * 0.25, 1e-12);
      } else if (slot == d3.slot) {
        ++count_d3;
        EXPECT_NEAR(prob, 0.5 * 0.75, 1e-12);
      } else {
        ++count_agent;
        EXPECT_NEAR(prob, 0.5 * 0.5, 1e-12);
      }
    }
    // Normalised by the batch's largest weight: 1/3 and 1/2 once d1 is in it.
    for (int i = 0; i < 8 && saw_d1; ++i) {
      const int64_t slot = s.keys[static_cast<size_t>(i)].slot;
      if (slot == d3.slot) {
        EXPECT_NEAR(s.batch.weight[i], 1.0 / 3, 1e-6);
      } else if (slot >= 2) {
        EXPECT_NEAR(s.batch.weight[i], 0.5, 1e-6);
      }
    }
    saw_d1 = false;
  }
  EXPECT_EQ(count_d1 + count_d3, count_agent);  // 4 and 4 of every 8
  // Stratified over the demonstrations' mass 4: each batch's 4 draws take
  // exactly one d1 (the slice [0, 1)) and three d3.
  EXPECT_EQ(count_d1, 2000);
  EXPECT_EQ(count_d3, 6000);
}

TEST(DemoFraction, FallsBackToOneDrawUntilBothRegionsHoldItemsAndRejectsBadValues) {
  PrioritizedReplay replay(WithDemoFraction(Config(8, 4, 0.3), 0.5));
  std::mt19937_64 rng(2);
  ReplaySample s;
  replay.Add(Make(7));  // no demonstrations yet: every item from the agent region
  ASSERT_TRUE(replay.Sample(4, 1.0, rng, s));
  for (int i = 0; i < 4; ++i) EXPECT_EQ(s.keys[static_cast<size_t>(i)].slot, 4);
  PrioritizedReplay demos_only(WithDemoFraction(Config(8, 4, 0.3), 0.5));
  demos_only.AddDemo(Make(1000, true));  // no agent items yet (before acting)
  ASSERT_TRUE(demos_only.Sample(4, 1.0, rng, s));
  for (int i = 0; i < 4; ++i) EXPECT_EQ(s.keys[static_cast<size_t>(i)].slot, 0);
  for (double bad : {-0.1, 1.0, std::nan("")}) {
    try {
      PrioritizedReplay r(WithDemoFraction(Config(8, 4, 0.3), bad));
      ADD_FAILURE() << bad << " was accepted";
    } catch (const StartupError& e) {
      EXPECT_NE(std::string(e.what()).find("replay.demo_fraction"), std::string::npos) << e.what();
    }
  }
}

TEST(PrioritizedReplay, DemonstrationsSurviveTenTimesCapacityOfAgentInserts) {
  PrioritizedReplay replay(Config(100, 20, 0.3));
  for (int d = 0; d < 20; ++d) ASSERT_TRUE(replay.AddDemo(Make(1000.0f + static_cast<float>(d), true)));
  EXPECT_FALSE(replay.AddDemo(Make(0, true)));  // region full
  for (int i = 0; i < 1000; ++i) replay.Add(Make(static_cast<float>(i)));
  EXPECT_EQ(replay.size(), 120);
  EXPECT_EQ(replay.num_demos(), 20);
  std::mt19937_64 rng(5);
  ReplaySample s;
  ASSERT_TRUE(replay.Sample(20, 1.0, rng, s, /*demos_only=*/true));
  std::set<int64_t> demo_slots;
  for (int i = 0; i < 20; ++i) {
    EXPECT_FLOAT_EQ(s.batch.is_demo[i], 1.0f);
    EXPECT_GE(s.batch.r[i], 1000.0f);  // still the demonstration's data
    demo_slots.insert(s.keys[static_cast<size_t>(i)].slot);
  }
  EXPECT_GE(demo_slots.size(), 15u);  // stratified over the 20 equal-priority demos
  // The agent region holds only the newest 100.
  ASSERT_TRUE(replay.Sample(500, 1.0, rng, s));
  for (int i = 0; i < 500; ++i) {
    if (s.batch.is_demo[i] == 0.0f) {
      EXPECT_GE(s.batch.r[i], 900.0f);
    }
  }
}

TEST(PrioritizedReplay, StaleAndInvalidUpdatesAreIgnoredAndCounted) {
  PrioritizedReplay replay(Config(2, 0, 1.0));
  const ReplayKey old_key = replay.Add(Make(1));
  replay.Add(Make(2));
  const ReplayKey new_key = replay.Add(Make(3));  // overwrites old_key's slot
  EXPECT_EQ(new_key.slot, old_key.slot);
  EXPECT_NE(new_key.generation, old_key.generation);
  const double before = replay.Probability(old_key.slot);
  EXPECT_EQ(replay.UpdatePriority(old_key, 100.0), PrioritizedReplay::UpdateResult::kStale);
  EXPECT_DOUBLE_EQ(replay.Probability(old_key.slot), before);
  EXPECT_EQ(replay.UpdatePriority({99, 0}, 1.0), PrioritizedReplay::UpdateResult::kStale);
  EXPECT_EQ(replay.UpdatePriority(new_key, std::nan("")), PrioritizedReplay::UpdateResult::kRejected);
  EXPECT_EQ(replay.UpdatePriority(new_key, -1.0), PrioritizedReplay::UpdateResult::kRejected);
  EXPECT_EQ(replay.UpdatePriority(new_key, INFINITY), PrioritizedReplay::UpdateResult::kRejected);
  EXPECT_EQ(replay.UpdatePriority(new_key, 3.0), PrioritizedReplay::UpdateResult::kApplied);
  const auto c = replay.counters();
  EXPECT_EQ(c.stale_updates, 2);
  EXPECT_EQ(c.rejected_priorities, 3);
  EXPECT_EQ(c.priority_updates, 1);
  EXPECT_DOUBLE_EQ(replay.max_priority(), 3.0);
}

TEST(PrioritizedReplay, PrioritiesAboveTheBoundAreRefused) {
  ReplayConfig config = Config(4, 0, 1.0);
  config.max_priority = 100.0;
  PrioritizedReplay replay(config);
  const ReplayKey a = replay.Add(Make(1)), b = replay.Add(Make(2));
  // A forged 1e30 would take every sample (P = 1e30 / (1e30 + 1)) and become
  // the priority of every new item.
  EXPECT_EQ(replay.UpdatePriority(a, 1e30), PrioritizedReplay::UpdateResult::kRejected);
  EXPECT_EQ(replay.UpdatePriority(a, 100.5), PrioritizedReplay::UpdateResult::kRejected);
  EXPECT_EQ(replay.UpdatePriority(b, 100.0), PrioritizedReplay::UpdateResult::kApplied);  // the bound itself
  EXPECT_EQ(replay.counters().rejected_priorities, 2);
  EXPECT_DOUBLE_EQ(replay.max_priority(), 100.0);
  EXPECT_DOUBLE_EQ(replay.Probability(a.slot), 1.0 / 101.0);  // a kept its initial priority 1
}

TEST(PrioritizedReplay, NewItemsEnterAtTheMaxPriority) {
  PrioritizedReplay replay(Config(8, 0, 1.0));
  replay.UpdatePriority(replay.Add(Make(0)), 5.0);
  const ReplayKey fresh = replay.Add(Make(1));
  EXPECT_DOUBLE_EQ(replay.Probability(fresh.slot), 0.5);  // both at p = 5
}

TEST(PrioritizedReplay, EmptyOneItemAndAllEpsilonCases) {
  PrioritizedReplay replay(Config(8, 4, 0.3));
  std::mt19937_64 rng(1);
  ReplaySample s;
  EXPECT_FALSE(replay.Sample(4, 1.0, rng, s));
  EXPECT_FALSE(replay.Sample(4, 1.0, rng, s, true));
  replay.Add(Make(7));
  ASSERT_TRUE(replay.Sample(4, 1.0, rng, s));
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(s.keys[static_cast<size_t>(i)].slot, 4);  // after the 4 demo slots
    EXPECT_DOUBLE_EQ(s.probabilities[static_cast<size_t>(i)], 1.0);
    EXPECT_FLOAT_EQ(s.batch.weight[i], 1.0f);
  }
  EXPECT_FALSE(replay.Sample(4, 1.0, rng, s, true));  // still no demonstrations
  // All priorities zero (+eps): every item equally likely, weights all 1.
  PrioritizedReplay flat(Config(6, 0, 0.3));
  for (int i = 0; i < 6; ++i) flat.UpdatePriority(flat.Add(Make(static_cast<float>(i))), 0.0 + 1e-3);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(flat.Probability(i), 1.0 / 6, 1e-12);
  ASSERT_TRUE(flat.Sample(6, 1.0, rng, s));
  std::set<int64_t> slots;
  for (const auto& k : s.keys) slots.insert(k.slot);
  EXPECT_EQ(slots.size(), 6u);  // stratified: one from each equal slice
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(s.batch.weight[i], 1.0f);
  PrioritizedReplay zeros(Config(3, 0, 0.3));
  for (int i = 0; i < 3; ++i) zeros.UpdatePriority(zeros.Add(Make(0)), 0.0);
  EXPECT_TRUE(zeros.Sample(3, 1.0, rng, s));  // stored as min_priority, still sampleable
}

TEST(PrioritizedReplay, OneInserterSamplerAndUpdaterAtOnce) {
  PrioritizedReplay replay(Config(1000, 0, 0.3));
  for (int i = 0; i < 100; ++i) replay.Add(Make(static_cast<float>(i)));
  std::atomic<bool> sampling_done{false};
  std::atomic<int64_t> inserted{100};
  std::thread inserter([&] {
    for (int i = 0; !sampling_done; ++i, ++inserted) replay.Add(Make(static_cast<float>(i)));
  });
  std::vector<ReplayKey> keys;
  std::mutex keys_mutex;
  constexpr int kBatches = 2000;
  std::thread sampler([&] {
    std::mt19937_64 rng(1);
    ReplaySample s;
    for (int b = 0; b < kBatches; ++b) {
      ASSERT_TRUE(replay.Sample(32, 1.0, rng, s));
      for (int i = 0; i < 32; ++i) ASSERT_FLOAT_EQ(s.batch.s(0, i), s.batch.r[i]);  // rows belong together
      std::lock_guard lock(keys_mutex);
      keys.insert(keys.end(), s.keys.begin(), s.keys.end());
    }
    sampling_done = true;
  });
  std::atomic<int64_t> offered{0};
  std::thread updater([&] {
    while (true) {
      const bool last = sampling_done;
      std::vector<ReplayKey> batch;
      {
        std::lock_guard lock(keys_mutex);
        batch.swap(keys);
      }
      for (const auto& k : batch) replay.UpdatePriority(k, 0.5);
      offered += static_cast<int64_t>(batch.size());
      if (last && batch.empty()) break;
    }
  });
  sampler.join();
  inserter.join();
  updater.join();
  const auto c = replay.counters();
  EXPECT_EQ(c.inserted, inserted.load());
  EXPECT_EQ(c.sampled, kBatches * 32);
  EXPECT_EQ(offered.load(), kBatches * 32);
  // Every update was either applied or recognised as stale (slot overwritten meanwhile).
  EXPECT_EQ(c.priority_updates + c.stale_updates, kBatches * 32);
  EXPECT_EQ(replay.size(), 1000);
}

}  // namespace
}  // namespace ddpgfd::replay
