#include "common/rt/periodic_ticker.h"

#include <cerrno>
#include <ctime>

namespace ddpgfd::rt {

namespace {
constexpr int64_t kNsPerS = 1'000'000'000;
timespec ToTimespec(int64_t ns) {
  timespec t{};
  t.tv_sec = ns / kNsPerS;
  t.tv_nsec = ns % kNsPerS;
  return t;
}
}  // namespace

PeriodicTicker::PeriodicTicker(int64_t period_ns) : period_ns_(period_ns) {}

PeriodicTicker::Tick PeriodicTicker::Wait() {
  if (next_ns_ == 0) next_ns_ = MonotonicNs() + period_ns_;
  const timespec deadline = ToTimespec(next_ns_);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
  Tick tick;
  tick.deadline_ns = next_ns_;
  tick.woke_ns = MonotonicNs();
  tick.lateness_ns = tick.woke_ns > next_ns_ ? tick.woke_ns - next_ns_ : 0;
  // Deadlines that passed while this tick was still asleep are missed: the
  // loop runs once for all of them.
  tick.missed = tick.lateness_ns / period_ns_;
  missed_ += tick.missed;
  ++ticks_;
  next_ns_ += (tick.missed + 1) * period_ns_;
  return tick;
}

}  // namespace ddpgfd::rt
