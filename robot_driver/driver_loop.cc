#include "robot_driver/driver_loop.h"

#include "common/rt/periodic_ticker.h"
#include "common/rt/realtime.h"
#include "common/time.h"

namespace ddpgfd::robot_driver {

DriverLoop::DriverLoop(const WatchdogConfig& watchdog, RobotBackend& backend,
                       rt::LatestValue<ReceivedCommand>& commands, rt::LatestValue<StateSample>& states,
                       rt::Wakeup* state_wakeup)
    : watchdog_(watchdog), backend_(backend), commands_(commands), states_(states), state_wakeup_(state_wakeup) {}

DriverMode DriverLoop::Tick(int64_t now_ns, int64_t backend_ns, int64_t now_utime) {
  ++ticks_;
  Add(counters_.ticks, 1);
  RobotReading reading;
  const bool have_reading = backend_.Read(backend_ns, &reading);
  if (have_reading) {
    reading_ = reading;
    has_reading_ = true;
  } else {
    Add(counters_.read_failures, 1);
  }
  if (commands_.TakeNewest(&command_)) {
    has_command_ = true;
    Add(counters_.commands_taken, 1);
  }

  WatchdogInput in;
  in.mode = mode_;
  in.applied = applied_;
  in.measured_qd = reading_.qd;
  in.has_command = has_command_;
  in.command_age_ns = now_ns - command_.received_ns;
  in.command_mode = command_.mode;
  in.command_qd = command_.qd;
  // No reading: nothing says where the arm is, which the driver treats as
  // the backend's fault (and never reports the old reading as new).
  in.backend_fault = !have_reading || reading_.fault;
  in.stopping = stopping_;
  if (have_reading && in.backend_fault && FaultResetRequested(watchdog_, in)) {
    in.backend_fault = !backend_.ClearFault();
    if (in.backend_fault) Add(counters_.backend_reset_refusals, 1);
  }
  const WatchdogOutput out = StepWatchdog(watchdog_, in);
  switch (out.fault) {
    case FaultCause::kNone: break;
    case FaultCause::kCommandTimeout: Add(counters_.timeout_faults, 1); break;
    case FaultCause::kBackend: Add(counters_.backend_faults, 1); break;
  }
  if (out.fault_reset) Add(counters_.fault_resets, 1);
  if (out.silence_hold) Add(counters_.silence_holds, 1);
  mode_ = out.mode;
  published_mode_.store(mode_, std::memory_order_relaxed);
  applied_ = out.qd;
  backend_.Write(applied_);

  if (have_reading) {
    StateSample sample;
    sample.utime = now_utime;
    sample.tick = ticks_;
    sample.mode = mode_;
    sample.reading = reading_;
    states_.Publish(sample);
    if (state_wakeup_ != nullptr) state_wakeup_->Notify();
  }
  return mode_;
}

bool DriverLoop::AtRestNow() const {
  for (const double v : applied_) {
    if (v != 0.0) return false;
  }
  return has_reading_ && AtRest(reading_.qd, watchdog_.rest_speed);
}

void DriverLoop::Run(const std::atomic<bool>& stop, int64_t stop_timeout_ns) {
  rt::PeriodicTicker ticker(kPeriodNs);
  rt::ResolveAllocationCounter();  // dlsym may allocate: before the first tick
  const int64_t allocations0 = rt::ThreadAllocations();
  const int64_t faults0 = rt::ThreadMinorFaults();
  int64_t stop_deadline_ns = 0;
  for (;;) {
    const rt::PeriodicTicker::Tick tick = ticker.Wait();
    lateness_.Record(tick.lateness_ns / 1000);
    Add(counters_.missed_ticks, tick.missed);
    // The backend's clock is the tick grid: the newest deadline that has
    // passed (missed ones included), free of wake-up jitter.
    Tick(tick.woke_ns, tick.deadline_ns + tick.missed * kPeriodNs, NowUtime());
    if (ticks_ % 1000 == 1) {  // getrusage is a system call: once a second
      if (allocations0 >= 0) counters_.loop_allocations.store(rt::ThreadAllocations() - allocations0, std::memory_order_relaxed);
      counters_.loop_minor_faults.store(rt::ThreadMinorFaults() - faults0, std::memory_order_relaxed);
    }
    if (!stopping_ && stop.load(std::memory_order_acquire)) {
      BeginStopping();
      stop_deadline_ns = tick.woke_ns + stop_timeout_ns;
    }
    if (stopping_ && (AtRestNow() || tick.woke_ns >= stop_deadline_ns)) return;
  }
}

}  // namespace ddpgfd::robot_driver
