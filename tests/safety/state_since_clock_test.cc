#include "safety/state_since_clock.h"

#include <gtest/gtest.h>

namespace ddpgfd::safety {
namespace {

// Wall clock 1.7e15 us (2023) when the monotonic clock reads 5e6 us.
constexpr int64_t kWall = 1'700'000'000'000'000, kMono = 5'000'000;

TEST(StateSinceClock, AStateThatBeganTwoSecondsAgoIsTwoSecondsBeforeTheWallClock) {
  StateSinceClock clock;
  EXPECT_EQ(clock.Utime(kMono - 2'000'000, kWall, kMono), kWall - 2'000'000);
}

TEST(StateSinceClock, OneStateKeepsOneTimeWhateverTheClockReadsSay) {
  StateSinceClock clock;
  const int64_t since = kMono - 1'000;
  const int64_t first = clock.Utime(since, kWall, kMono);
  // Later statuses of the same state: the wall clock read 3 us before the
  // monotonic one, then 7 us after it, then after an NTP step of +250 ms.
  EXPECT_EQ(clock.Utime(since, kWall + 100'000 - 3, kMono + 100'000), first);
  EXPECT_EQ(clock.Utime(since, kWall + 200'000 + 7, kMono + 200'000), first);
  EXPECT_EQ(clock.Utime(since, kWall + 550'000, kMono + 300'000), first);
}

TEST(StateSinceClock, ANewStateIsConvertedAtItsOwnStart) {
  StateSinceClock clock;
  clock.Utime(kMono - 1'000, kWall, kMono);
  // The next state began 40 ms later on the monotonic clock; read 0.5 s on,
  // with the wall clock 9 us ahead of where it was.
  EXPECT_EQ(clock.Utime(kMono + 40'000, kWall + 500'009, kMono + 500'000), kWall + 40'009);
  // And back to the first instant counts as new too (a conversion, not a cache of old ones).
  EXPECT_EQ(clock.Utime(kMono - 1'000, kWall + 600'000, kMono + 600'000), kWall - 1'000);
}

}  // namespace
}  // namespace ddpgfd::safety
