#pragma once

#include <atomic>
#include <cstdint>

#include "common/rt/latency_histogram.h"
#include "common/rt/latest_value.h"
#include "common/rt/wakeup.h"
#include "robot_driver/driver_watchdog.h"
#include "robot_driver/robot_backend.h"

namespace ddpgfd::robot_driver {

// An accepted command, as the I/O thread hands it to the loop (fixed size,
// trivially copyable: it travels through a LatestValue mailbox).
struct ReceivedCommand {
  int64_t received_ns = 0;  // CLOCK_MONOTONIC when it was accepted
  int64_t seq = 0;
  int64_t state_seq = 0;
  DriverMode mode = DriverMode::kHold;  // CommandModeFromWire(mode)
  JointArray qd{};
};

// One tick's measurement and mode, as the loop hands it to the publisher thread.
struct StateSample {
  int64_t utime = 0;  // when it was measured, us since the Unix epoch
  int64_t tick = 0;
  DriverMode mode = DriverMode::kHold;
  RobotReading reading;
};

// Counters of the loop: written by the loop thread only, read by any.
struct DriverLoopCounters {
  std::atomic<int64_t> ticks{0};
  std::atomic<int64_t> missed_ticks{0};     // deadlines skipped (PeriodicTicker)
  std::atomic<int64_t> commands_taken{0};   // new commands the loop picked up
  std::atomic<int64_t> silence_holds{0};    // VELOCITY -> HOLD: no command for hold_after
  std::atomic<int64_t> timeout_faults{0};   // FAULT: no command for fault_after
  std::atomic<int64_t> backend_faults{0};   // FAULT: the backend reported one (or no reading)
  std::atomic<int64_t> read_failures{0};    // ticks without a reading
  std::atomic<int64_t> fault_resets{0};     // FAULT -> HOLD
  std::atomic<int64_t> backend_reset_refusals{0};  // the backend would not clear its fault
  // Run() only: heap allocations by the loop thread since its first tick (-1
  // without the allocation counter preloaded) and its minor page faults,
  // sampled once a second. Both must stay 0 after start-up.
  std::atomic<int64_t> loop_allocations{-1};
  std::atomic<int64_t> loop_minor_faults{0};
};

// The driver's 1 kHz loop (DESIGN.md "Safety"): each tick reads the arm,
// takes the newest accepted command from the I/O thread's mailbox, runs the
// watchdog (driver_watchdog.h), writes the velocity to the arm and hands the
// state to the publisher thread (a mailbox and an eventfd wake-up). Tick()
// takes no lock, allocates nothing, logs nothing and makes no blocking call
// (the wake-up is one non-blocking write), which driver_loop_test checks
// with the allocation counter.
class DriverLoop {
 public:
  static constexpr int64_t kPeriodNs = 1'000'000;  // 1 kHz

  DriverLoop(const WatchdogConfig& watchdog, RobotBackend& backend, rt::LatestValue<ReceivedCommand>& commands,
             rt::LatestValue<StateSample>& states, rt::Wakeup* state_wakeup);

  // One tick at `now_ns` (CLOCK_MONOTONIC: the commands' ages), with
  // `backend_ns` the backend's clock (Run passes the tick grid: the newest
  // deadline passed) and `now_utime` the wall clock that stamps the
  // measurement; returns the mode after it.
  DriverMode Tick(int64_t now_ns, int64_t backend_ns, int64_t now_utime);

  // Ticks every kPeriodNs on absolute deadlines (late ticks counted and
  // skipped) until `stop` is set; then holds (decelerating as the watchdog
  // does) until the arm is at rest, for at most `stop_timeout_ns`. The
  // caller has made this thread SCHED_FIFO.
  void Run(const std::atomic<bool>& stop, int64_t stop_timeout_ns);

  // The shutdown hold: commands are ignored from now on.
  void BeginStopping() { stopping_ = true; }
  // At rest with the ramp at zero (the last reading's velocities).
  bool AtRestNow() const;

  DriverMode mode() const { return mode_; }  // the loop's thread
  // The mode after the newest tick, for any thread.
  DriverMode published_mode() const { return published_mode_.load(std::memory_order_relaxed); }
  const JointArray& applied() const { return applied_; }
  const DriverLoopCounters& counters() const { return counters_; }
  // Wake-up lateness of the ticks (us), for the log.
  const rt::LatencyHistogram& lateness() const { return lateness_; }

 private:
  static void Add(std::atomic<int64_t>& c, int64_t n) {
    c.store(c.load(std::memory_order_relaxed) + n, std::memory_order_relaxed);
  }

  WatchdogConfig watchdog_;
  RobotBackend& backend_;
  rt::LatestValue<ReceivedCommand>& commands_;
  rt::LatestValue<StateSample>& states_;
  rt::Wakeup* state_wakeup_;

  DriverMode mode_ = DriverMode::kHold;
  std::atomic<DriverMode> published_mode_{DriverMode::kHold};
  JointArray applied_{};
  RobotReading reading_;
  bool has_reading_ = false;
  ReceivedCommand command_;
  bool has_command_ = false;
  bool stopping_ = false;
  int64_t ticks_ = 0;
  DriverLoopCounters counters_;
  rt::LatencyHistogram lateness_;
};

}  // namespace ddpgfd::robot_driver
