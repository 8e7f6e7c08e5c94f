#pragma once

#include <atomic>
#include <cstdint>

#include "common/time.h"

namespace ddpgfd {

// Liveness of a service's main loop: the loop calls Beat() on every pass (and
// in every wait it makes), and the systemd watchdog (systemd_notify.h) vouches
// for the process only while the newest beat is recent -- so a loop that hangs
// gets the service restarted, not only a process that died. Wait-free: the
// real-time loops may beat too.
class Heartbeat {
 public:
  Heartbeat() { Beat(); }
  void Beat() { last_us_.store((MonotonicNs() / 1000), std::memory_order_relaxed); }
  int64_t age_us() const { return (MonotonicNs() / 1000) - last_us_.load(std::memory_order_relaxed); }

 private:
  std::atomic<int64_t> last_us_{0};
};

}  // namespace ddpgfd
