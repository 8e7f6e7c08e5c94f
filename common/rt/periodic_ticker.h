#pragma once

#include <cstdint>

#include "common/time.h"

namespace ddpgfd::rt {

using ddpgfd::MonotonicNs;  // CLOCK_MONOTONIC, ns: the ticks' clock

// A fixed-rate tick on absolute deadlines (clock_nanosleep TIMER_ABSTIME):
// the period never drifts with the loop's own run time. A tick that wakes
// after the next deadline has already passed has missed the deadlines in
// between: they are counted and skipped, and the loop runs once, now, with
// the next deadline the first one still ahead -- never a burst of catch-up
// ticks (MuJoCo's simulate and libfranka's users both report what bursts do).
class PeriodicTicker {
 public:
  explicit PeriodicTicker(int64_t period_ns);

  struct Tick {
    int64_t deadline_ns = 0;  // when this tick was due
    int64_t woke_ns = 0;      // when it began
    int64_t lateness_ns = 0;  // woke - deadline (>= 0)
    int64_t missed = 0;       // deadlines skipped just before this tick
  };

  // Sleeps until the next deadline (restarting after signals) and returns it.
  Tick Wait();

  int64_t period_ns() const { return period_ns_; }
  int64_t ticks() const { return ticks_; }
  int64_t missed() const { return missed_; }

 private:
  int64_t period_ns_;
  int64_t next_ns_ = 0;
  int64_t ticks_ = 0, missed_ = 0;
};

}  // namespace ddpgfd::rt
