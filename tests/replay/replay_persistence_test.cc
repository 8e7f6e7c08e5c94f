// The replay server's pieces that decide what survives: the transition log,
// the priority snapshots (the rate limiter: rate_limiter_test.cc).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <tuple>
#include <vector>

#include "common/error.h"
#include "common/lcm_event_log.h"
#include "replay_server/priority_snapshot.h"
#include "replay_server/replay_log.h"

namespace ddpgfd::replay {
namespace {

namespace fs = std::filesystem;

ddpgfd_msgs::transition_batch_t Batch(int32_t actor, int64_t seq, int n) {
  ddpgfd_msgs::transition_batch_t b{};
  b.actor_id = actor;
  b.seq = seq;
  b.num_transitions = n;
  for (int i = 0; i < n; ++i) {
    ddpgfd_msgs::transition_t t{};
    t.obs_dim = 2;
    t.act_dim = 1;
    t.episode_step = i;
    t.s = {static_cast<float>(seq), static_cast<float>(i)};
    t.a = {0.5f};
    t.s_next = t.s;
    t.s_n = t.s;
    t.n = 1;
    t.gamma_n = 0.9f;
    b.transitions.push_back(t);
  }
  return b;
}

TEST(ReplayLog, ReopensWithEveryBatchAndCutsATornTail) {
  const fs::path dir = fs::temp_directory_path() / ("replay-log-" + std::to_string(getpid()));
  fs::remove_all(dir);
  const std::string path = (dir / "transitions.lcmlog").string();
  {
    ReplayLog log(path, [](const auto&) { FAIL() << "a new log holds nothing"; });
    for (int64_t seq = 0; seq < 5; ++seq) ASSERT_TRUE(log.Append(Batch(3, seq, 4)).ok());
  }
  // A crash mid-write: half an event at the end.
  const auto whole = fs::file_size(path);
  {
    std::ofstream out(path, std::ios::app | std::ios::binary);
    const char junk[] = {'\xED', '\xA1', '\xDA', '\x01', 0, 0, 0, 0, 0, 0};
    out.write(junk, sizeof(junk));
  }
  std::vector<int64_t> seqs;
  {
    ReplayLog log(path, [&](const ddpgfd_msgs::transition_batch_t& b) {
      EXPECT_EQ(b.actor_id, 3);
      EXPECT_EQ(b.num_transitions, 4);
      EXPECT_EQ(b.transitions[2].s[1], 2.0f);
      seqs.push_back(b.seq);
    });
    EXPECT_EQ(log.restored_batches(), 5);
    EXPECT_EQ(log.torn_bytes(), 10);
    EXPECT_EQ(fs::file_size(path), whole);
    ASSERT_TRUE(log.Append(Batch(3, 5, 1)).ok());
  }
  EXPECT_EQ(seqs, (std::vector<int64_t>{0, 1, 2, 3, 4}));
  int64_t count = 0;
  ReplayLog again(path, [&](const auto&) { ++count; });
  EXPECT_EQ(count, 6);
  fs::remove_all(dir);
}

// Six batches of actor 3 (seqs 0..5), and where each event starts.
std::vector<int64_t> WriteSix(const std::string& path) {
  std::vector<int64_t> offsets;
  ReplayLog log(path, [](const auto&) {});
  for (int64_t seq = 0; seq < 6; ++seq) {
    offsets.push_back(static_cast<int64_t>(fs::exists(path) ? fs::file_size(path) : 0));
    EXPECT_TRUE(log.Append(Batch(3, seq, 4)).ok());
  }
  offsets.push_back(static_cast<int64_t>(fs::file_size(path)));
  return offsets;
}

void Poke(const std::string& path, int64_t offset, const std::vector<uint8_t>& bytes) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(offset);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::vector<int64_t> RestoredSeqs(const std::string& path, ReplayLog** out_log, std::unique_ptr<ReplayLog>* holder) {
  std::vector<int64_t> seqs;
  *holder = std::make_unique<ReplayLog>(path, [&](const ddpgfd_msgs::transition_batch_t& b) { seqs.push_back(b.seq); });
  *out_log = holder->get();
  return seqs;
}

TEST(ReplayLog, ADamagedRegionIsSkippedAndTheBatchesAfterItAreKept) {
  const fs::path dir = fs::temp_directory_path() / ("replay-log-damage-" + std::to_string(getpid()));
  fs::remove_all(dir);
  const std::string path = (dir / "transitions.lcmlog").string();
  // One damaged sync byte in event 2 (the tester's case): events 0, 1 and 3..5 stay.
  {
    const auto at = WriteSix(path);
    Poke(path, at[2], {0x00});
    std::unique_ptr<ReplayLog> holder;
    ReplayLog* log = nullptr;
    EXPECT_EQ(RestoredSeqs(path, &log, &holder), (std::vector<int64_t>{0, 1, 3, 4, 5}));
    EXPECT_EQ(log->damaged_regions(), 1);
    EXPECT_EQ(log->skipped_bytes(), at[3] - at[2]);
    EXPECT_EQ(log->torn_bytes(), 0);
    EXPECT_EQ(static_cast<int64_t>(fs::file_size(path)), at[6]);  // nothing intact is cut
  }
  fs::remove_all(dir);
  // Event 1's data length set to 0x7fffffff (bytes 24..27 of its header): no crash, the rest stays.
  {
    const auto at = WriteSix(path);
    Poke(path, at[1] + 24, {0x7f, 0xff, 0xff, 0xff});
    std::unique_ptr<ReplayLog> holder;
    ReplayLog* log = nullptr;
    EXPECT_EQ(RestoredSeqs(path, &log, &holder), (std::vector<int64_t>{0, 2, 3, 4, 5}));
    EXPECT_EQ(log->skipped_bytes(), at[2] - at[1]);
    // Appending goes on after the last intact event; a second restore reads the same plus it.
    ASSERT_TRUE(log->Append(Batch(3, 6, 1)).ok());
    holder.reset();
    EXPECT_EQ(RestoredSeqs(path, &log, &holder), (std::vector<int64_t>{0, 2, 3, 4, 5, 6}));
  }
  fs::remove_all(dir);
  // A byte flipped inside event 4's data (it no longer decodes): skipped the same way.
  {
    const auto at = WriteSix(path);
    Poke(path, at[4] + 28 + 11 + 4, {0x7f, 0x7f, 0x7f, 0x7f});  // inside the type's hash
    std::unique_ptr<ReplayLog> holder;
    ReplayLog* log = nullptr;
    const auto seqs = RestoredSeqs(path, &log, &holder);
    EXPECT_EQ(seqs.size(), 5u);
    EXPECT_EQ(std::count(seqs.begin(), seqs.end(), 4), 0);
  }
  fs::remove_all(dir);
}

TEST(ReplayLog, ALogOfAnotherChannelIsRefused) {
  const fs::path dir = fs::temp_directory_path() / ("replay-log-other-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "transitions.lcmlog").string();
  {
    std::vector<uint8_t> event;
    const uint8_t data[2] = {1, 2};
    EncodeLcmEvent(0, 1, "DEMOS", data, 2, &event);
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(event.data()), static_cast<std::streamsize>(event.size()));
  }
  EXPECT_THROW(ReplayLog(path, [](const auto&) {}), StartupError);
  fs::remove_all(dir);
}

// A full disk, made with RLIMIT_FSIZE (a write past the limit fails with
// EFBIG after a short write, as one past a full disk fails with ENOSPC).
TEST(ReplayLog, AFailedAppendIsCutBackAndLoggingResumesWhenThereIsSpace) {
  const fs::path dir = fs::temp_directory_path() / ("replay-log-full-" + std::to_string(getpid()));
  fs::remove_all(dir);
  const std::string path = (dir / "transitions.lcmlog").string();
  const auto at = WriteSix(path);
  const int64_t event_bytes = at[1] - at[0];
  {
    ReplayLog log(path, [](const auto&) {});
    signal(SIGXFSZ, SIG_IGN);
    rlimit old{};
    ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
    rlimit full = old;
    full.rlim_cur = static_cast<rlim_t>(at[6] + event_bytes / 2);  // room for half an event
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &full), 0);
    const Status refused = log.Append(Batch(3, 6, 4));
    const Status again = log.Append(Batch(3, 6, 4));
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &old), 0);
    EXPECT_FALSE(refused.ok());
    EXPECT_FALSE(again.ok());
    EXPECT_NE(refused.message().find("cut back to the last whole event"), std::string::npos) << refused.message();
    EXPECT_EQ(log.failed_appends(), 2);
    EXPECT_EQ(static_cast<int64_t>(fs::file_size(path)), at[6]);  // the half event is gone
    // Space again: the resend is logged after the last whole event.
    ASSERT_TRUE(log.Append(Batch(3, 6, 4)).ok());
    ASSERT_TRUE(log.Append(Batch(3, 7, 4)).ok());
  }
  std::unique_ptr<ReplayLog> holder;
  ReplayLog* log = nullptr;
  EXPECT_EQ(RestoredSeqs(path, &log, &holder), (std::vector<int64_t>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(log->torn_bytes(), 0);
  EXPECT_EQ(log->damaged_regions(), 0);
  holder.reset();
  fs::remove_all(dir);
}

// Bounded disk (issue 13, item 7): the log keeps what the replay still
// holds, and a stream with nothing left keeps its last seq.
TEST(ReplayLog, CompactionKeepsTheNewestBatchesAndEveryStreamsLastSeq) {
  const fs::path dir = fs::temp_directory_path() / ("replay-log-compact-" + std::to_string(getpid()));
  fs::remove_all(dir);
  const std::string path = (dir / "transitions.lcmlog").string();
  int64_t full_size = 0;
  {
    ReplayLog log(path, [](const auto&) {});
    // Actor 1: seqs 0..9 first; then actor 2: seqs 0..29; 10 transitions each.
    for (int64_t seq = 0; seq < 10; ++seq) ASSERT_TRUE(log.Append(Batch(1, seq, 10)).ok());
    for (int64_t seq = 0; seq < 30; ++seq) ASSERT_TRUE(log.Append(Batch(2, seq, 10)).ok());
    full_size = static_cast<int64_t>(fs::file_size(path));
    // Not yet at min_bytes: nothing happens.
    auto not_yet = log.CompactIfLarge(100, full_size + 1);
    ASSERT_TRUE(not_yet.ok());
    EXPECT_FALSE(*not_yet);
    // The replay holds 100 transitions: the newest 10 batches of actor 2 (seqs 20..29).
    auto done = log.CompactIfLarge(100, 1);
    ASSERT_TRUE(done.ok()) << done.status().message();
    EXPECT_TRUE(*done);
    EXPECT_EQ(log.compactions(), 1);
    EXPECT_EQ(log.size_bytes(), static_cast<int64_t>(fs::file_size(path)));
    // Logging goes on after it.
    ASSERT_TRUE(log.Append(Batch(2, 30, 10)).ok());
  }
  // 10 + 1 batches of ~40 plus one empty one: about a third of the 40 written.
  EXPECT_LT(static_cast<int64_t>(fs::file_size(path)), full_size / 3);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  std::vector<std::tuple<int32_t, int64_t, int32_t>> restored;  // actor, seq, transitions
  ReplayLog reopened(path, [&](const ddpgfd_msgs::transition_batch_t& b) {
    restored.emplace_back(b.actor_id, b.seq, b.num_transitions);
  });
  std::vector<std::tuple<int32_t, int64_t, int32_t>> expected{{1, 9, 0}};  // actor 1: only where it was
  for (int64_t seq = 20; seq <= 30; ++seq) expected.emplace_back(2, seq, 10);
  EXPECT_EQ(restored, expected);
  EXPECT_EQ(reopened.damaged_regions(), 0);
  EXPECT_EQ(reopened.torn_bytes(), 0);
  fs::remove_all(dir);
}

TEST(PrioritySnapshot, RoundTripsAndRefusesDamage) {
  const std::string path = (fs::temp_directory_path() / ("snapshot-" + std::to_string(getpid()))).string();
  std::vector<PrioritizedReplay::SlotPriority> items{{{0, 1}, 0.25}, {{7, 3}, 12.5}, {{9, 0}, 1e-6}};
  SavePrioritySnapshot(path, items);
  const auto back = LoadPrioritySnapshot(path);
  ASSERT_TRUE(back);
  ASSERT_EQ(back->size(), 3u);
  EXPECT_EQ((*back)[1].key.slot, 7);
  EXPECT_EQ((*back)[1].key.generation, 3);
  EXPECT_EQ((*back)[1].priority, 12.5);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(30);
    f.put('\x7F');
  }
  EXPECT_THROW(LoadPrioritySnapshot(path), std::runtime_error);
  fs::resize_file(path, 20);
  EXPECT_THROW(LoadPrioritySnapshot(path), std::runtime_error);
  fs::remove(path);
  EXPECT_FALSE(LoadPrioritySnapshot(path));
}

TEST(PrioritizedReplaySnapshot, GivesEveryHeldItemItsPriority) {
  ReplayConfig c;
  c.obs_dim = 2;
  c.act_dim = 1;
  c.capacity = 4;
  c.demo_capacity = 2;
  PrioritizedReplay replay(c);
  Transition t;
  t.s = t.s_next = t.s_n = {0, 0};
  t.a = {0};
  const ReplayKey demo = *replay.AddDemo(t);
  std::vector<ReplayKey> agent;
  for (int i = 0; i < 6; ++i) agent.push_back(replay.Add(t));  // wraps: 4 held
  ASSERT_EQ(replay.UpdatePriority(agent[5], 3.0), PrioritizedReplay::UpdateResult::kApplied);
  ASSERT_EQ(replay.UpdatePriority(demo, 0.5), PrioritizedReplay::UpdateResult::kApplied);
  const auto snapshot = replay.PrioritySnapshot();
  ASSERT_EQ(snapshot.size(), 5u);
  for (const auto& s : snapshot) {
    if (s.key == agent[5]) {
      EXPECT_NEAR(s.priority, 3.0, 1e-9);
    }
    if (s.key == demo) {
      EXPECT_NEAR(s.priority, 0.5, 1e-9);
    }
  }
}

}  // namespace
}  // namespace ddpgfd::replay
