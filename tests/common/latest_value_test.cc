// The wait-free latest-value mailbox: one writer and one reader at full
// speed; the reader only ever sees whole values, never an older one after a
// newer, and the newest one last.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <thread>

#include "common/rt/latest_value.h"

namespace ddpgfd::rt {
namespace {

struct Sample {
  int64_t seq = -1;
  std::array<double, 7> joints{};  // every joint holds seq: a torn value would mix two
};

TEST(LatestValue, NothingUntilPublished) {
  LatestValue<Sample> box;
  Sample s;
  EXPECT_FALSE(box.TakeNewest(&s));
  EXPECT_EQ(s.seq, -1);
  Sample v;
  v.seq = 7;
  box.Publish(v);
  ASSERT_TRUE(box.TakeNewest(&s));
  EXPECT_EQ(s.seq, 7);
  EXPECT_FALSE(box.TakeNewest(&s));  // read already
  v.seq = 8;
  box.Publish(v);
  v.seq = 9;
  box.Publish(v);  // 8 superseded before it was read
  ASSERT_TRUE(box.TakeNewest(&s));
  EXPECT_EQ(s.seq, 9);
}

TEST(LatestValue, ConcurrentWriterAndReaderNeverTearOrGoBack) {
  LatestValue<Sample> box;
  constexpr int64_t kWrites = 2'000'000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    Sample v;
    for (int64_t i = 0; i < kWrites; ++i) {
      v.seq = i;
      v.joints.fill(static_cast<double>(i));
      box.Publish(v);
    }
    done = true;
  });
  int64_t last = -1, reads = 0, torn = 0, backwards = 0;
  Sample s;
  while (true) {
    const bool finished = done.load();
    while (box.TakeNewest(&s)) {
      ++reads;
      for (double x : s.joints) torn += x != static_cast<double>(s.seq) ? 1 : 0;
      backwards += s.seq <= last ? 1 : 0;
      last = s.seq;
    }
    if (finished) break;
  }
  writer.join();
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(backwards, 0);
  EXPECT_EQ(last, kWrites - 1);  // the newest value is the last one read
  EXPECT_GT(reads, 1);
}

}  // namespace
}  // namespace ddpgfd::rt
