#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "common/bus/bus.h"
#include "common/bus/bus_config.h"
#include "common/time.h"

namespace ddpgfd::testing {

// Messages received on a transport thread, waited for on the test's thread.
template <typename T>
class Inbox {
 public:
  std::function<void(const T&)> Handler() {
    return [this](const T& m) {
      std::lock_guard lock(mutex_);
      messages_.push_back(m);
      cv_.notify_all();
    };
  }
  // Waits until at least n messages arrived; returns how many there are.
  size_t WaitFor(size_t n, int64_t timeout_ms) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [&] { return messages_.size() >= n; });
    return messages_.size();
  }
  std::vector<T> Messages() {
    std::lock_guard lock(mutex_);
    return messages_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<T> messages_;
};

// Polls `done` every 5 ms for up to timeout_ms.
inline bool Eventually(const std::function<bool()>& done, int64_t timeout_ms) {
  const int64_t deadline = MonotonicNs() + timeout_ms * 1'000'000;
  while (!done()) {
    if (MonotonicNs() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// LCM is best-effort, and a datagram sent right after a transport starts was
// seen to vanish under load (twice in ~100 ctest runs). Before a test counts
// on a single message, probe until one round-trips on BENCH_LCM (the LCM
// training URL in network mode; instant in-process).
inline bool WaitUntilLive(bus::Bus& bus, int64_t timeout_ms = 5000) {
  std::atomic<bool> got{false};
  auto probe = bus.Subscribe(bus::kBenchLcm, std::function<void(const ddpgfd_msgs::bench_payload_t&)>(
                                                 [&](const ddpgfd_msgs::bench_payload_t&) { got = true; }));
  auto publisher = bus.MakePublisher(bus::kBenchLcm);
  ddpgfd_msgs::bench_payload_t m{};
  const int64_t deadline = MonotonicNs() + timeout_ms * 1'000'000;
  while (!got && MonotonicNs() < deadline) {
    publisher.PublishBestEffort(m);  // repeated until heard
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return got;
}

// Bus configs of the three transports, as the tests use them.
inline bus::BusConfig InProcessConfig() {
  bus::BusConfig c;
  c.transport = bus::TransportKind::kInProcess;
  return c;
}
inline bus::BusConfig AllOnLcmConfig() {
  bus::BusConfig c;
  c.channels.MoveAllTo(bus::BusKind::kLcmTraining);
  return c;
}
inline bus::BusConfig AllOnDdsConfig() {
  bus::BusConfig c;
  c.channels.MoveAllTo(bus::BusKind::kDds);
  return c;
}

}  // namespace ddpgfd::testing
