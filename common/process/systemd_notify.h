#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <condition_variable>
#include <thread>

#include "common/mutex.h"
#include "common/thread_annotations.h"

namespace ddpgfd {

// systemd's service notification protocol (sd_notify(3), through Debian's
// libsystemd) for a service under a Type=notify unit:
// - READY=1 when this object is made: make it once the service serves (bus up,
//   state restored, subscriptions made), not before;
// - WATCHDOG=1 every half WatchdogSec= (WATCHDOG_USEC) from a thread of its
//   own, but only while `alive(max_age_us)` says the main loop beat within
//   that half period: a hung loop stops the pings and systemd restarts or
//   stops the unit as its Restart= says;
// - STOPPING=1 when destroyed.
// Outside systemd (no NOTIFY_SOCKET) it does nothing and starts no thread.
class ServiceNotifier {
 public:
  using Alive = std::function<bool(int64_t max_age_us)>;
  ServiceNotifier(const std::string& status, Alive alive);
  ~ServiceNotifier();
  ServiceNotifier(const ServiceNotifier&) = delete;
  ServiceNotifier& operator=(const ServiceNotifier&) = delete;

  // STATUS=... (systemctl status shows it).
  void Status(const std::string& status);
  // Half the watchdog period (the ping interval), 0 without a watchdog.
  int64_t ping_interval_us() const { return ping_interval_us_; }

 private:
  void PingLoop();

  Alive alive_;
  bool under_systemd_;  // NOTIFY_SOCKET was set
  int64_t ping_interval_us_ = 0;
  Mutex mutex_;
  std::condition_variable wake_;
  bool stop_ GUARDED_BY(mutex_) = false;
  std::thread pinger_;
};

// Alive for a loop that counts its passes (the 1 kHz gate and driver loops
// count ticks): true when the count moved since the previous call.
ServiceNotifier::Alive CounterAdvances(std::function<int64_t()> count);

}  // namespace ddpgfd
