// The replay server over the in-process bus: batches built with another n or
// gamma than the server trains with are refused and counted; a learner
// learns its network sizes from the server (no simulator needed).
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <thread>
#include <vector>

#include "common/bus/bus.h"
#include "common/mutex.h"
#include "learner/replay_sizes.h"
#include "msgs/episode_message.h"
#include "replay_server/replay_service.h"

namespace ddpgfd {
namespace {

core::Episode MakeEpisode(int steps) {
  core::Episode e;
  for (int t = 0; t < steps; ++t) e.steps.push_back({{static_cast<float>(t), 1, 2}, {0.1f, 0.2f}, 0.0f, 0.0f});
  e.final_obs = {static_cast<float>(steps), 1, 2};
  return e;
}

bus::BusConfig InProcess() {
  bus::BusConfig c;
  c.transport = bus::TransportKind::kInProcess;
  return c;
}

// A 12-step batch of actor 7 built with the server's n and gamma.
ddpgfd_msgs::transition_batch_t Batch(int64_t stream, int64_t seq, int64_t first_unacked = 0) {
  auto batch = msgs::EpisodeToBatch(MakeEpisode(12), 10, 0.97f, false, 0, /*actor_id=*/7, seq);
  batch.seq = seq;
  batch.stream_id = stream;
  batch.first_unacked_seq = first_unacked;
  return batch;
}

replay::ReplayServiceConfig ServerConfig() {
  replay::ReplayServiceConfig c;
  c.obs_dim = 3;
  c.act_dim = 2;
  c.n_step = 10;
  c.gamma = 0.97;
  c.rate_limiter.replay_ratio = 0;  // never holds
  return c;
}

template <typename Pred>
bool Eventually(Pred pred) {
  for (int i = 0; i < 200; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

TEST(ReplayService, RefusesAndCountsBatchesBuiltWithAnotherNOrGamma) {
  bus::Bus bus(InProcess());
  replay::ReplayService server(bus, ServerConfig());
  auto pub = bus.MakePublisher(bus::kTransitions);
  auto send = [&](int64_t seq, int n, float gamma) {
    auto batch = msgs::EpisodeToBatch(MakeEpisode(12), n, gamma, false, 0, /*actor_id=*/7, seq);
    batch.seq = seq;
    ASSERT_TRUE(pub.Publish(batch).ok());
  };
  send(0, 10, 0.97f);  // the server's n and gamma: stored
  send(1, 5, 0.97f);   // another n: refused
  send(2, 10, 0.9f);   // another gamma: refused
  send(3, 10, 0.97f);  // stored
  ASSERT_TRUE(Eventually([&] { return server.next_seqs()[{7, 0}] == 4; }));
  const auto c = server.counters();
  EXPECT_EQ(c.batches_stored, 2);
  EXPECT_EQ(c.transitions_stored, 24);
  EXPECT_EQ(c.rejected_batches, 2);
  EXPECT_EQ(c.mismatched_batches, 2);
  EXPECT_EQ(server.size(), 24);
}

// The tester's loss: a never-wait actor started while the server was away,
// whose batch 2 reached the server first; starting the stream there and
// acknowledging it cumulatively made the actor forget batches 0 and 1.
TEST(ReplayService, RefusesAndCountsBatchesWithValuesBeyondItsBounds) {
  bus::Bus bus(InProcess());
  replay::ReplayServiceConfig config = ServerConfig();
  config.max_abs_obs = 1000;
  config.max_abs_reward = 100;
  replay::ReplayService server(bus, config);
  auto pub = bus.MakePublisher(bus::kTransitions);
  auto send = [&](int64_t seq, const std::function<void(ddpgfd_msgs::transition_t&)>& damage) {
    auto batch = Batch(0, seq);
    damage(batch.transitions[5]);
    ASSERT_TRUE(pub.Publish(batch).ok());
  };
  send(0, [](auto&) {});                                 // stored
  send(1, [](auto& t) { t.a[1] = 1.5f; });               // an action the policy cannot give
  send(2, [](auto& t) { t.s_next[0] = -2000; });         // an observation beyond 1000
  send(3, [](auto& t) { t.r = 101; });                   // a reward beyond 100
  send(4, [](auto& t) { t.a[0] = -1.0f; t.r = -100; });  // at the bounds: stored
  ASSERT_TRUE(Eventually([&] { return server.next_seqs()[{7, 0}] == 5; }));
  const auto c = server.counters();
  EXPECT_EQ(c.batches_stored, 2);
  EXPECT_EQ(c.rejected_batches, 3);
  EXPECT_EQ(c.mismatched_batches, 0);
  EXPECT_EQ(server.size(), 24);
}

TEST(ReplayService, SampleRequestsBeyondTheQueueLimitsAreRefusedAndCounted) {
  bus::Bus bus(InProcess());
  replay::ReplayServiceConfig config = ServerConfig();
  config.rate_limiter.replay_ratio = 1;
  config.rate_limiter.min_size = 1'000'000;  // never reached: the first request waits at the head of the queue
  config.max_pending_requests_per_learner = 8;
  config.max_pending_requests = 10;
  replay::ReplayService server(bus, config);
  auto pub = bus.MakePublisher(bus::kSampleRequest);
  auto request = [&](int32_t learner, int64_t id) {
    ddpgfd_msgs::sample_request_t r{};
    r.learner_id = learner;
    r.request_id = id;
    r.batch_size = 64;
    r.num_batches = 1;
    r.beta = 1;
    ASSERT_TRUE(pub.Publish(r).ok());
  };
  for (int64_t id = 0; id < 20; ++id) request(1, id);  // 8 queued, 12 refused
  EXPECT_EQ(server.counters().refused_requests, 12);
  for (int64_t id = 0; id < 5; ++id) request(2, id);  // 2 more fit the 10 in all
  EXPECT_EQ(server.counters().refused_requests, 15);
  request(1, 3);  // a resend of one still queued: ignored, not refused
  EXPECT_EQ(server.counters().refused_requests, 15);
}

TEST(ReplayService, AStreamStartsAtSeqZeroWhicheverBatchArrivesFirst) {
  bus::Bus bus(InProcess());
  replay::ReplayService server(bus, ServerConfig());
  auto pub = bus.MakePublisher(bus::kTransitions);
  std::vector<int64_t> acked;
  Mutex mutex;
  auto sub = bus.Subscribe<ddpgfd_msgs::transition_ack_t>(bus::kTransitionAck, [&](const ddpgfd_msgs::transition_ack_t& a) {
    MutexLock lock(mutex);
    if (a.actor_id == 7 && a.stream_id == 55) acked.push_back(a.acked_seq);
  });
  auto send = [&](int64_t seq) {
    auto batch = Batch(55, seq);
    batch.never_wait = true;
    ASSERT_TRUE(pub.Publish(batch).ok());
  };
  send(2);
  ASSERT_TRUE(Eventually([&] { return server.counters().out_of_order_batches == 1; }));
  EXPECT_EQ(server.counters().batches_stored, 0);
  {
    MutexLock lock(mutex);  // nothing acknowledged past a batch the server does not hold
    for (int64_t a : acked) EXPECT_EQ(a, -1);
  }
  // The actor resends from its oldest unacknowledged batch: all three are stored, once.
  send(0);
  send(1);
  send(2);
  ASSERT_TRUE(Eventually([&] { return server.next_seqs()[{7, 55}] == 3; }));
  EXPECT_EQ(server.counters().batches_stored, 3);
  EXPECT_EQ(server.counters().duplicate_batches, 0);
  MutexLock lock(mutex);
  ASSERT_FALSE(acked.empty());
  EXPECT_EQ(acked.back(), 2);
}

// A restarted actor (the same id, a new process) starts a new stream at seq
// 0: its batches are new data, not duplicates of its earlier process's.
TEST(ReplayService, ARestartedActorsNewStreamIsStoredNotTakenForDuplicates) {
  bus::Bus bus(InProcess());
  replay::ReplayService server(bus, ServerConfig());
  auto pub = bus.MakePublisher(bus::kTransitions);
  auto send = [&](int64_t stream, int64_t seq) { ASSERT_TRUE(pub.Publish(Batch(stream, seq)).ok()); };
  for (int64_t seq = 0; seq < 3; ++seq) send(1, seq);
  ASSERT_TRUE(Eventually([&] { return server.next_seqs()[{7, 1}] == 3; }));
  send(2, 0);
  send(2, 1);
  send(1, 2);  // a late copy from the first process: a duplicate
  ASSERT_TRUE(Eventually([&] { return server.next_seqs()[{7, 2}] == 2 && server.counters().duplicate_batches == 1; }));
  EXPECT_EQ(server.counters().batches_stored, 5);
  EXPECT_EQ(server.size(), 5 * 12);
}

// An actor that no longer holds the start of its stream (an earlier server
// without a data directory acknowledged it, or the actor dropped it over its
// budget) says where it now starts: the server skips there, counts it, and
// never skips past a batch it could still get, nor backwards.
TEST(ReplayService, AStreamSkipsToTheOldestBatchTheActorHoldsAndNoFurther) {
  bus::Bus bus(InProcess());
  replay::ReplayService server(bus, ServerConfig());
  auto pub = bus.MakePublisher(bus::kTransitions);
  auto send = [&](int64_t seq, int64_t first_unacked) { ASSERT_TRUE(pub.Publish(Batch(9, seq, first_unacked)).ok()); };
  send(101, 100);  // holds 100 and 101: 0..99 are gone
  ASSERT_TRUE(Eventually([&] { return server.counters().out_of_order_batches == 1; }));
  EXPECT_EQ(server.counters().skipped_batches, 100);
  send(100, 100);
  send(101, 100);
  ASSERT_TRUE(Eventually([&] { return server.next_seqs()[{7, 9}] == 102; }));
  send(103, 90);   // an older claim: no skip backwards, and 102 is still awaited
  send(105, 200);  // a claim past the batch itself: ignored
  ASSERT_TRUE(Eventually([&] { return server.counters().out_of_order_batches == 3; }));
  EXPECT_EQ((server.next_seqs()[{7, 9}]), 102);
  EXPECT_EQ(server.counters().skipped_batches, 100);
  EXPECT_EQ(server.counters().batches_stored, 2);
}

TEST(ReplayService, TellsALearnerItsSizes) {
  bus::Bus bus(InProcess());
  replay::ReplayService server(bus, ServerConfig());
  bool stopped = true;
  const auto sizes = learner::AskReplayForSizes(bus, 0, 5.0, &stopped);
  ASSERT_TRUE(sizes.has_value());
  EXPECT_FALSE(stopped);
  EXPECT_EQ(sizes->obs_dim, 3);
  EXPECT_EQ(sizes->act_dim, 2);
  EXPECT_EQ(server.counters().bad_requests, 0);
}

TEST(ReplayService, NoServerNoSizes) {
  bus::Bus bus(InProcess());
  bool stopped = true;
  EXPECT_FALSE(learner::AskReplayForSizes(bus, 0, 0.3, &stopped).has_value());
  EXPECT_FALSE(stopped);
}

}  // namespace
}  // namespace ddpgfd
