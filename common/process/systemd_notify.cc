#include "common/process/systemd_notify.h"

#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <utility>

namespace ddpgfd {

namespace {

// The message to systemd; an error is logged once per kind, never fatal: a
// service keeps serving when the manager is away.
void Notify(const std::string& state) {
  const int r = sd_notify(0, state.c_str());
  if (r < 0) spdlog::warn("sd_notify({}): error {}", state.substr(0, state.find('\n')), -r);
}

}  // namespace

ServiceNotifier::ServiceNotifier(const std::string& status, Alive alive)
    // Read once, at start-up: nothing in a service sets the environment.
    // NOLINTNEXTLINE(concurrency-mt-unsafe)
    : alive_(std::move(alive)), under_systemd_(std::getenv("NOTIFY_SOCKET") != nullptr) {
  if (!under_systemd_) return;
  uint64_t watchdog_us = 0;
  // > 0 only when WATCHDOG_USEC is set and WATCHDOG_PID (if set) is this process.
  if (sd_watchdog_enabled(0, &watchdog_us) > 0) ping_interval_us_ = static_cast<int64_t>(watchdog_us / 2);
  Notify("READY=1\nSTATUS=" + status);
  if (ping_interval_us_ > 0) {
    spdlog::info("systemd: ready; watchdog every {} ms", ping_interval_us_ / 1000);
    pinger_ = std::thread([this] { PingLoop(); });
  } else {
    spdlog::info("systemd: ready");
  }
}

ServiceNotifier::~ServiceNotifier() {
  {
    MutexLock lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (pinger_.joinable()) pinger_.join();
  if (under_systemd_) Notify("STOPPING=1");
}

void ServiceNotifier::Status(const std::string& status) {
  if (under_systemd_) Notify("STATUS=" + status);
}

void ServiceNotifier::PingLoop() {
  bool was_alive = true;
  MutexLock lock(mutex_);
  while (!stop_) {
    lock.Unlock();
    // The loop must have beaten within the last ping interval; one missed
    // ping is tolerated by the manager (it waits a whole WatchdogSec).
    const bool alive = alive_(ping_interval_us_);
    if (alive) Notify("WATCHDOG=1");
    if (alive != was_alive) {
      if (alive) {
        spdlog::warn("systemd watchdog: the main loop runs again; pinging");
      } else {
        spdlog::error("systemd watchdog: the main loop has not run for {} ms; no ping (systemd acts at WatchdogSec)",
                      ping_interval_us_ / 1000);
      }
      was_alive = alive;
    }
    lock.Lock();
    if (!stop_) lock.WaitFor(wake_, std::chrono::microseconds(ping_interval_us_));
  }
}

ServiceNotifier::Alive CounterAdvances(std::function<int64_t()> count) {
  auto last = std::make_shared<int64_t>(-1);
  return [count = std::move(count), last](int64_t /*max_age_us*/) {
    const int64_t now = count();
    const bool moved = now != *last;
    *last = now;
    return moved;
  };
}

}  // namespace ddpgfd
