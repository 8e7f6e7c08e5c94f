#pragma once

#include <cstdint>

namespace ddpgfd::safety {

// SAFETY_STATUS's `state_since_utime`: the wall-clock time the gate's current
// state began. The loop keeps that instant on its monotonic clock; the wall
// time is converted once, when a new state begins, and then repeated as is.
// Converting it again for every status (wall_now - (mono_now - since)) moved
// it by the microseconds between the two clock reads, so one fault looked like
// several to whoever tells faults apart by it (the trainer's fault count was
// 50 for the gate log's 38 in docs/RESULTS.md's robot-learning run).
// Pure; one writer (the gate's publisher thread).
class StateSinceClock {
 public:
  // The wall-clock time of `since_mono_us`, given a pair of clock reads taken
  // now. The same `since_mono_us` gives the same answer as the first time.
  int64_t Utime(int64_t since_mono_us, int64_t wall_now_us, int64_t mono_now_us) {
    if (!known_ || since_mono_us != since_mono_us_) {
      known_ = true;
      since_mono_us_ = since_mono_us;
      since_utime_ = wall_now_us - (mono_now_us - since_mono_us);
    }
    return since_utime_;
  }

 private:
  bool known_ = false;
  int64_t since_mono_us_ = 0, since_utime_ = 0;
};

}  // namespace ddpgfd::safety
