#pragma once

#include <cstdint>

namespace ddpgfd {

// Wall-clock time in microseconds since the Unix epoch: the `utime` of every message.
int64_t NowUtime();

// CLOCK_MONOTONIC in nanoseconds: durations and same-host latencies.
int64_t MonotonicNs();

}  // namespace ddpgfd
