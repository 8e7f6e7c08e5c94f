// ActorService's stream to the replay server, in-process (no server runs):
// a never-wait actor keeps acting while nothing acknowledges, holds its
// unacknowledged batches within max_unacked_mb, drops the oldest beyond it,
// counts them, and tells the server where its stream now starts.
#include "actor/actor_service.h"

#include <gtest/gtest.h>

#include <vector>

#include "common/bus/bus.h"
#include "common/mutex.h"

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
  for (const auto& b : seen) {
    EXPECT_EQ(b.stream_id, stream);
    EXPECT_EQ(b.actor_id, 3);
    EXPECT_TRUE(b.never_wait);
    EXPECT_EQ(b.first_unacked_seq, std::max<int64_t>(0, b.seq + 1 - held)) << "seq " << b.seq;  // first sends only
    if (b.seq == 5) break;
  }
}

}  // namespace
}  // namespace ddpgfd
