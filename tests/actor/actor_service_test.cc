// ActorService's stream to the replay server, in-process (no server runs):
// a never-wait actor keeps acting while nothing acknowledges, holds its
// unacknowledged batches within max_unacked_mb, drops the oldest beyond it,
// counts them, and tells the server where its stream now starts; forged
// acknowledgements and weights versions (the training bus is not
// authenticated) are refused and counted.
#include "actor/actor_service.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <thread>
#include <vector>

#include "common/bus/bus.h"
#include "common/mutex.h"
#include "core/observation_normalizer.h"
#include "msgs/policy_weights.h"
#include "nn/mlp.h"

namespace ddpgfd {
namespace {

TEST(ActorService, ANeverWaitActorHoldsWhatIsUnacknowledgedWithinItsBudgetAndCountsWhatItDrops) {
  bus::BusConfig bc;
  bc.transport = bus::TransportKind::kInProcess;
  bus::Bus bus(bc);
  Mutex mutex;
  std::vector<ddpgfd_msgs::transition_batch_t> seen;
  auto sub = bus.Subscribe<ddpgfd_msgs::transition_batch_t>(bus::kTransitions, [&](const ddpgfd_msgs::transition_batch_t& b) {
    MutexLock lock(mutex);
    seen.push_back(b);
  });
  actor::ActorServiceConfig c;
  c.actor_id = 3;
  c.task = "peg";
  c.never_wait = true;
  c.initial_weights = true;
  c.max_episodes = 6;
  c.resend_after_s = 0.2;
  c.max_unacked_mb = 0.04;
  actor::ActorService actor(bus, c);
  actor.Run();
  EXPECT_EQ(actor.episodes(), 6);
  EXPECT_EQ(actor.batches_sent(), 6);
  EXPECT_LE(actor.unacked_bytes(), static_cast<int64_t>(0.04 * 1024 * 1024));
  EXPECT_GT(actor.unacked_bytes(), 0);
  MutexLock lock(mutex);
  ASSERT_FALSE(seen.empty());
  // One batch is ~15 kB (a peg episode): the budget holds two, so of six,
  // the oldest four are dropped, and every batch sent after a drop names the
  // oldest one still held.
  const int64_t batch_bytes = seen.front().getEncodedSize();
  const int64_t held = static_cast<int64_t>(0.04 * 1024 * 1024) / batch_bytes;
  ASSERT_GE(held, 1);
  ASSERT_LT(held, 6) << "one batch is " << batch_bytes << " bytes: the budget would hold all six";
  EXPECT_EQ(actor.dropped_batches(), 6 - held);
  int64_t stream = seen.front().stream_id;
  EXPECT_GT(stream, 0);
  std::set<int64_t> sent;
  for (const auto& b : seen) {
    EXPECT_EQ(b.stream_id, stream);
    EXPECT_EQ(b.actor_id, 3);
    EXPECT_TRUE(b.never_wait);
    // A batch's first send (a slow host may resend older ones in between,
    // naming the oldest held at that later time).
    if (!sent.insert(b.seq).second) continue;
    EXPECT_EQ(b.first_unacked_seq, std::max<int64_t>(0, b.seq + 1 - held)) << "seq " << b.seq;
  }
  EXPECT_EQ(sent.size(), 6u);
}

TEST(ActorService, AnAckBeyondWhatWasSentIsRefusedAndForgetsNothing) {
  bus::BusConfig bc;
  bc.transport = bus::TransportKind::kInProcess;
  bus::Bus bus(bc);
  auto acks = bus.MakePublisher(bus::kTransitionAck);
  Mutex mutex;
  std::vector<ddpgfd_msgs::transition_batch_t> seen;
  // At the first batch: a forged ack through seq 2^62 (the stream id is in
  // every batch on the bus), then the server's real ack of seq 0.
  auto sub = bus.Subscribe<ddpgfd_msgs::transition_batch_t>(bus::kTransitions, [&](const ddpgfd_msgs::transition_batch_t& b) {
    bool first;
    {
      MutexLock lock(mutex);
      seen.push_back(b);
      first = seen.size() == 1;
    }
    if (!first) return;
    ddpgfd_msgs::transition_ack_t ack{};
    ack.actor_id = b.actor_id;
    ack.stream_id = b.stream_id;
    ack.server_id = 77;
    ack.acked_seq = int64_t{1} << 62;
    ASSERT_TRUE(acks.Publish(ack).ok());
    ack.acked_seq = 0;
    ASSERT_TRUE(acks.Publish(ack).ok());
  });
  actor::ActorServiceConfig c;
  c.actor_id = 4;
  c.task = "peg";
  c.never_wait = true;
  c.initial_weights = true;
  c.max_episodes = 3;
  c.resend_after_s = 0.3;  // at the stop it waits this long for acks
  actor::ActorService actor(bus, c);
  actor.Run();
  EXPECT_EQ(actor.refused_messages(), 1);
  EXPECT_EQ(actor.dropped_batches(), 0);
  MutexLock lock(mutex);
  std::map<int64_t, int64_t> sends, bytes;  // per seq
  for (const auto& b : seen) {
    ++sends[b.seq];
    bytes[b.seq] = b.getEncodedSize();
  }
  ASSERT_EQ(sends.size(), 3u);
  // Seqs 1 and 2 are still held for the server (the forged ack would have
  // made the actor forget them); seq 0 was really acknowledged.
  EXPECT_EQ(actor.unacked_bytes(), bytes[1] + bytes[2]);
}

// Weights of the slot task's actor shape (2 -> 64 -> 64 -> 2), tagged `version`.
ddpgfd_msgs::policy_weights_t SlotWeights(int64_t version) {
  nn::MlpSpec spec;
  spec.sizes = {2, 64, 64, 2};
  spec.output = nn::Activation::kTanh;
  return msgs::ToWeightsMessage(nn::Mlp(spec, 5), core::ObservationNormalizer::Identity(2), version, 0);
}

TEST(ActorService, AWeightsVersionPastTheWindowIsRefusedAndTheLearnersNextOneIsTaken) {
  bus::BusConfig bc;
  bc.transport = bus::TransportKind::kInProcess;
  bus::Bus bus(bc);
  auto weights = bus.MakePublisher(bus::kPolicyWeights);
  actor::ActorServiceConfig c;
  c.task = "slot";
  c.initial_weights = true;
  c.max_version_jump = 1000;
  actor::ActorService actor(bus, c);
  EXPECT_EQ(actor.policy_version(), -1);  // initial weights
  ASSERT_TRUE(weights.Publish(SlotWeights(40)).ok());
  EXPECT_EQ(actor.policy_version(), 40);  // the first: from any version (a resumed learner's)
  ASSERT_TRUE(weights.Publish(SlotWeights(int64_t{1} << 62)).ok());
  EXPECT_EQ(actor.policy_version(), 40);
  ASSERT_TRUE(weights.Publish(SlotWeights(1041)).ok());  // 1001 past 40
  EXPECT_EQ(actor.policy_version(), 40);
  EXPECT_EQ(actor.refused_messages(), 2);
  ASSERT_TRUE(weights.Publish(SlotWeights(1040)).ok());  // exactly the window: a restarted learner's jump
  EXPECT_EQ(actor.policy_version(), 1040);
  ASSERT_TRUE(weights.Publish(SlotWeights(1041)).ok());
  EXPECT_EQ(actor.policy_version(), 1041);
  EXPECT_EQ(actor.refused_messages(), 2);
}

// The launcher's view of an actor is its --summary_out file (issue 13: never
// telemetry): totals, and "recent", the last eval_episodes episodes -- checked
// here against the EPISODE_REPORTs the same episodes produced.
TEST(ActorService, TheSummaryFileHoldsTheTotalsAndTheLastEvalEpisodesOutcomes) {
  bus::BusConfig bc;
  bc.transport = bus::TransportKind::kInProcess;
  bus::Bus bus(bc);
  Mutex mutex;
  std::vector<ddpgfd_msgs::episode_report_t> reports;
  auto sub = bus.Subscribe<ddpgfd_msgs::episode_report_t>(bus::kEpisodeReport, [&](const ddpgfd_msgs::episode_report_t& r) {
    MutexLock lock(mutex);
    reports.push_back(r);
  });
  const std::string summary = ::testing::TempDir() + "/actor-summary-" + std::to_string(getpid()) + ".json";
  actor::ActorServiceConfig c;
  c.task = "slot";
  c.never_wait = true;  // nothing acknowledges here
  c.initial_weights = true;
  c.noise = 0.5;        // a mix of successes and failures
  c.max_episodes = 40;
  c.eval_episodes = 3;
  c.eval_every_episodes = 4;  // episodes 4, 8, ..., 40 without noise (a robot actor's curve)
  c.resend_after_s = 0.2;
  c.summary_out = summary;
  actor::ActorService actor(bus, c);
  actor.Run();
  actor.WriteSummary();
  std::ifstream in(summary);
  const auto j = nlohmann::json::parse(in);
  MutexLock lock(mutex);
  ASSERT_EQ(reports.size(), 40u);
  int64_t steps = 0, successes = 0;
  for (const auto& r : reports) {
    steps += r.steps;
    successes += r.success ? 1 : 0;
  }
  EXPECT_EQ(j["env_steps"].get<int64_t>(), steps);
  EXPECT_EQ(j["episodes"].get<int64_t>(), 40);
  EXPECT_EQ(j["successes"].get<int64_t>(), successes);
  EXPECT_EQ(j["batches"].get<int64_t>(), 40);
  const auto& recent = j["recent"];
  EXPECT_EQ(recent["episodes"].get<int64_t>(), 3);
  int64_t last_successes = 0;
  double sparse = 0, shaped = 0, final_shaped = 0;
  for (size_t i = 37; i < 40; ++i) {
    last_successes += reports[i].success ? 1 : 0;
    sparse += reports[i].sparse_return;
    shaped += reports[i].shaped_return;
    final_shaped += reports[i].final_shaped;
  }
  EXPECT_EQ(recent["successes"].get<int64_t>(), last_successes);
  EXPECT_NEAR(recent["mean_sparse_return"].get<double>(), sparse / 3, 1e-5);
  EXPECT_NEAR(recent["mean_shaped_return"].get<double>(), shaped / 3, 1e-5);
  EXPECT_NEAR(recent["mean_final_shaped"].get<double>(), final_shaped / 3, 1e-5);
  // The noise-free episodes, in order: when each ended and whether it succeeded.
  std::vector<std::pair<int64_t, bool>> noise_free;
  for (const auto& r : reports) {
    if (r.is_eval) noise_free.emplace_back(r.utime, r.success != 0);
  }
  ASSERT_EQ(noise_free.size(), 10u);
  ASSERT_EQ(j["noise_free"].size(), 10u);
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(j["noise_free"][i][0].get<int64_t>(), noise_free[i].first) << i;
    EXPECT_EQ(j["noise_free"][i][1].get<bool>(), noise_free[i].second) << i;
  }
  std::remove(summary.c_str());
}

}  // namespace
}  // namespace ddpgfd

namespace ddpgfd {
namespace {

TEST(ActorService, AnActorHeldForItsAcknowledgementsKeepsReportingThatItWaits) {
  // A sim actor whose batch the replay server holds (its rate limiter: the
  // learner is behind) is waiting, not silent: `ddpgfd status` and the
  // launcher read its ACTOR_STATS. Nothing acknowledges here, so after its
  // first episode it waits for good.
  bus::BusConfig bc;
  bc.transport = bus::TransportKind::kInProcess;
  bus::Bus bus(bc);
  Mutex mutex;
  std::vector<ddpgfd_msgs::actor_stats_t> stats;
  auto sub = bus.Subscribe<ddpgfd_msgs::actor_stats_t>(bus::kActorStats, [&](const ddpgfd_msgs::actor_stats_t& s) {
    MutexLock lock(mutex);
    stats.push_back(s);
  });
  actor::ActorServiceConfig c;
  c.actor_id = 4;
  c.task = "slot";
  c.initial_weights = true;
  c.max_unacked = 1;
  c.stats_every_s = 0.2;
  c.resend_after_s = 3.0;  // no resend within the 2.5 s watched (and the stop waits at most this for acks)
  actor::ActorService actor(bus, c);
  std::thread run([&] { actor.Run(); });
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  const int64_t steps = actor.env_steps();
  actor.Stop();
  run.join();
  EXPECT_EQ(actor.batches_sent(), 1);  // one episode, then held
  MutexLock lock(mutex);
  int waiting_reports = 0;
  for (const auto& s : stats) {
    if (s.waiting && s.env_steps_total == steps && s.unacked_batches == 1) ++waiting_reports;
  }
  // ~2.3 s of waiting at one report per 0.2 s: about 11; before the fix, none.
  EXPECT_GE(waiting_reports, 6) << stats.size() << " reports in all";
}

}  // namespace
}  // namespace ddpgfd
