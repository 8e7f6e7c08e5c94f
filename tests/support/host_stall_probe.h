#pragma once

// A probe of the host itself for the real-time cases: a thread per CPU at the gate's
// SCHED_FIFO priority that sleeps to absolute 1 ms deadlines (as the gate's
// loop does) and records how late it wakes. On this VM the whole guest is
// sometimes descheduled for tens of ms (cyclictest, idle, 2026-12-17: 47
// wake-ups of 30,000 at least 2 ms late, one 31 ms), which no process in it
// can prevent. A failed case whose probe saw such a stall prints the
// HOST-STALL line, and tests/support/rt_attempts runs it again: the bounds
// stay as they are, a run the host starved is void.
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <thread>
#include <vector>

namespace ddpgfd::testing {

class HostStallProbe {
 public:
  static constexpr int64_t kStallNs = 2'000'000;  // a wake-up this late is a host stall

  // One thread pinned to each CPU: the hypervisor may deschedule one vCPU
  // alone, and a thread waiting on it (a driver's publisher, the gate's
  // I/O) stalls while the other CPU runs on.
  HostStallProbe() {
    const unsigned cpus = std::max(1u, std::thread::hardware_concurrency());
    for (unsigned cpu = 0; cpu < cpus; ++cpu) {
      threads_.emplace_back([this] { Run(); });
      sched_param p{};
      p.sched_priority = 80;  // the gate's and the driver's loop priority
      fifo_ = pthread_setschedparam(threads_.back().native_handle(), SCHED_FIFO, &p) == 0;
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      pthread_setaffinity_np(threads_.back().native_handle(), sizeof(set), &set);
    }
  }
  ~HostStallProbe() {
    stop_ = true;
    for (auto& t : threads_) t.join();
  }
  HostStallProbe(const HostStallProbe&) = delete;
  HostStallProbe& operator=(const HostStallProbe&) = delete;

  int64_t stalls() const { return stalls_.load(); }
  double max_late_ms() const { return static_cast<double>(max_late_ns_.load()) * 1e-6; }
  // The line rt_attempts looks for (only when the host stalled).
  void Report() const {
    if (stalls() > 0) {
      std::printf("HOST-STALL: %lld wake-ups of a FIFO probe at least %.0f ms late, the worst %.1f ms%s\n",
                  static_cast<long long>(stalls()), static_cast<double>(kStallNs) * 1e-6, max_late_ms(),
                  fifo_ ? "" : " (the probe is not SCHED_FIFO)");
    } else {
      std::printf("host stall probe: no wake-up %.0f ms late (worst %.2f ms)\n", static_cast<double>(kStallNs) * 1e-6,
                  max_late_ms());
    }
    std::fflush(stdout);
  }

 private:
  void Run() {
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    while (!stop_) {
      next.tv_nsec += 1'000'000;
      if (next.tv_nsec >= 1'000'000'000) {
        next.tv_nsec -= 1'000'000'000;
        ++next.tv_sec;
      }
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
      timespec now{};
      clock_gettime(CLOCK_MONOTONIC, &now);
      const int64_t late = (now.tv_sec - next.tv_sec) * 1'000'000'000 + (now.tv_nsec - next.tv_nsec);
      int64_t seen = max_late_ns_.load();
      while (late > seen && !max_late_ns_.compare_exchange_weak(seen, late)) {
      }
      if (late >= kStallNs) {
        ++stalls_;
        next = now;  // skip the missed deadlines, as the gate does
      }
    }
  }

  std::atomic<bool> stop_{false};
  std::atomic<int64_t> stalls_{0}, max_late_ns_{0};
  bool fifo_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace ddpgfd::testing
