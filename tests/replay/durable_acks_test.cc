// Acknowledged means on disk (issue 13, item 5): with durable_acks the replay
// server acknowledges a batch only after fdatasync of its transition log
// returned ok, one sync per group of batches. This binary defines fdatasync
// itself (the replay code linked into it calls this one), so a test can make
// the disk fail to sync and see that nothing is acknowledged meanwhile.
#include <gtest/gtest.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <functional>
#include <thread>

#include "common/bus/bus.h"
#include "common/mutex.h"
#include "msgs/episode_message.h"
#include "replay_server/replay_service.h"

namespace {
std::atomic<bool> g_sync_fails{false};
std::atomic<bool> g_sync_held{false};  // a slow disk: fdatasync waits while set
std::atomic<int64_t> g_syncs{0};
}  // namespace

extern "C" int fdatasync(int fd) {
  g_syncs++;
  while (g_sync_held) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (g_sync_fails) {
    errno = EIO;
    return -1;
  }
  return static_cast<int>(syscall(SYS_fdatasync, fd));
}

namespace ddpgfd {
namespace {

namespace fs = std::filesystem;

ddpgfd_msgs::transition_batch_t Batch(int64_t seq) {
  core::Episode e;
  for (int t = 0; t < 12; ++t) e.steps.push_back({{static_cast<float>(t), 1, 2}, {0.1f, 0.2f}, 0.0f, 0.0f});
  e.final_obs = {12, 1, 2};
  auto batch = msgs::EpisodeToBatch(e, 10, 0.97f, false, 0, /*actor_id=*/7, seq);
  batch.seq = seq;
  batch.stream_id = 99;
  return batch;
}

// The highest acked_seq seen for stream 99 of actor 7 (-1: none).
struct AckWatch {
  Mutex mutex;
  int64_t highest GUARDED_BY(mutex) = -1;
  int64_t Highest() {
    MutexLock lock(mutex);
    return highest;
  }
  bus::Subscription Watch(bus::Bus& bus) {
    return bus.Subscribe<ddpgfd_msgs::transition_ack_t>(bus::kTransitionAck, [this](const ddpgfd_msgs::transition_ack_t& a) {
      if (a.actor_id != 7 || a.stream_id != 99) return;
      MutexLock lock(mutex);
      highest = std::max(highest, a.acked_seq);
    });
  }
};

bus::BusConfig InProcess() {
  bus::BusConfig c;
  c.transport = bus::TransportKind::kInProcess;
  return c;
}

replay::ReplayServiceConfig ServerConfig(const fs::path& dir, bool durable) {
  replay::ReplayServiceConfig c;
  c.obs_dim = 3;
  c.act_dim = 2;
  c.n_step = 10;
  c.gamma = 0.97;
  c.rate_limiter.replay_ratio = 0;
  c.data_dir = dir.string();
  c.durable_acks = durable;
  return c;
}

bool Eventually(const std::function<bool()>& pred, int ms = 3000) {
  for (int i = 0; i < ms / 10; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

TEST(DurableAcksTest, NothingIsAcknowledgedWhileTheLogCannotBeSynced) {
  const fs::path dir = fs::temp_directory_path() / ("ddpgfd-durable-acks-" + std::to_string(getpid()));
  for (const bool durable : {true, false}) {
    fs::remove_all(dir);
    bus::Bus bus(InProcess());
    AckWatch watch;
    const bus::Subscription sub = watch.Watch(bus);
    replay::ReplayService server(bus, ServerConfig(dir, durable));
    auto pub = bus.MakePublisher(bus::kTransitions);
    // The disk stops syncing: five batches are written (the kernel has them) but not durable.
    g_sync_fails = true;
    for (int64_t seq = 0; seq < 5; ++seq) ASSERT_TRUE(pub.Publish(Batch(seq)).ok());
    ASSERT_TRUE(Eventually([&] { return server.next_seqs()[{7, 99}] == 5; }));
    if (durable) {
      // Give a wrong ack every chance to appear (re-acks run each stats period).
      std::this_thread::sleep_for(std::chrono::milliseconds(1500));
      EXPECT_EQ(watch.Highest(), -1) << "acknowledged before the log was on disk";
      EXPECT_GE(server.counters().sync_failures, 1);
      EXPECT_EQ(server.counters().log_syncs, 0);
      // The disk recovers; the actor resends what is unacknowledged.
      g_sync_fails = false;
      for (int64_t seq = 0; seq < 5; ++seq) ASSERT_TRUE(pub.Publish(Batch(seq)).ok());
      ASSERT_TRUE(Eventually([&] { return watch.Highest() == 4; })) << watch.Highest();
      EXPECT_GE(server.counters().log_syncs, 1);
      EXPECT_EQ(server.counters().batches_stored, 5);   // stored once
      EXPECT_EQ(server.counters().duplicate_batches, 5);
    } else {
      // The control: without durable_acks the same batches are acknowledged at once.
      ASSERT_TRUE(Eventually([&] { return watch.Highest() == 4; })) << watch.Highest();
      EXPECT_EQ(server.counters().log_syncs, 0);
    }
    g_sync_fails = false;
  }
  fs::remove_all(dir);
}

// A directory removed after everything in the test has let go of it.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / (name + std::to_string(getpid()))) {
    fs::remove_all(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

TEST(DurableAcksTest, ABurstIsSyncedInGroupsNotOncePerBatch) {
  const TempDir temp("ddpgfd-durable-burst-");
  const fs::path& dir = temp.path;
  bus::Bus bus(InProcess());
  AckWatch watch;
  const bus::Subscription sub = watch.Watch(bus);
  replay::ReplayService server(bus, ServerConfig(dir, /*durable=*/true));
  auto pub = bus.MakePublisher(bus::kTransitions);
  // The first batch's sync is slow: meanwhile 1,999 more queue up.
  g_sync_held = true;
  const int64_t syncs_before = g_syncs;
  ASSERT_TRUE(pub.Publish(Batch(0)).ok());
  ASSERT_TRUE(Eventually([&] { return g_syncs > syncs_before; }));
  for (int64_t seq = 1; seq < 2000; ++seq) ASSERT_TRUE(pub.Publish(Batch(seq)).ok());
  g_sync_held = false;
  ASSERT_TRUE(Eventually([&] { return watch.Highest() == 1999; }, 20000)) << watch.Highest();
  const auto counters = server.counters();
  EXPECT_EQ(counters.batches_stored, 2000);
  // One sync for batch 0, then the 1,999 queued in groups of at most 256
  // (kMaxGroup): ceil(1999 / 256) = 8 more -- not one per batch.
  EXPECT_EQ(counters.log_syncs, 9);
}

}  // namespace
}  // namespace ddpgfd
