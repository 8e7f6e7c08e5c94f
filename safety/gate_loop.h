#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "common/rt/latency_histogram.h"
#include "common/rt/latest_value.h"
#include "common/rt/wakeup.h"
#include "safety/gate_config.h"
#include "safety/gate_supervisor.h"
#include "safety/pipeline.h"

namespace ddpgfd::safety {

// What the I/O threads hand the loop (fixed size: no allocation to pass).
struct StateMail {
  RobotStateInput state;
  int64_t utime = 0;  // the driver's measurement time (wall clock)
};
struct CommandMail {
  AgentCommandInput command;
};
struct ClearMail {
  int64_t serial = 0;
};

// What the loop hands the publisher thread after every tick.
struct LoopOutput {
  int64_t tick = 0;
  int64_t tick_us = 0;  // monotonic
  int64_t state_seq = 0, state_utime = 0;
  DriverMode mode = DriverMode::kHold;
  JointArray qd{};
  GateState state = GateState::kHold;
  FaultCode fault = FaultCode::kNone;
  int64_t state_since_us = 0;  // monotonic
  std::array<bool, kJoints> velocity_limited{};
  SupervisorCounters counters;
  int64_t missed_ticks = 0;
  int64_t allocations = -1;   // on the loop's thread since Run began (-1: not measured)
  int64_t minor_faults = 0;   // on the loop's thread since Run began
};

// The gate's 1 kHz loop: mailboxes in, supervisor and pipeline, mailbox
// out. Tick() is the body (tests drive it with simulated time); Run() calls
// it on absolute 1 ms deadlines on a thread that is already real-time. The
// body takes no lock, allocates nothing, logs nothing and makes one system
// call (the publisher's wake-up); every 100 ticks Run reads its thread's
// page-fault count (getrusage).
class GateLoop {
 public:
  explicit GateLoop(const GateConfig& config);

  rt::LatestValue<StateMail>& state_mailbox() { return state_in_; }
  rt::LatestValue<CommandMail>& command_mailbox() { return command_in_; }
  rt::LatestValue<ClearMail>& clear_mailbox() { return clear_in_; }
  rt::LatestValue<LoopOutput>& output() { return output_; }
  rt::Wakeup& output_ready() { return output_ready_; }

  void Tick(int64_t now_us);
  void Run(const std::atomic<bool>& stop);

  // Written by the loop only; read by any thread.
  const rt::LatencyHistogram& wakeup_lateness() const { return wakeup_us_; }
  const rt::LatencyHistogram& compute_time() const { return compute_us_; }

 private:
  JointLimits limits_;
  ForceTermConfig force_;
  CartesianLimits box_;
  Supervisor supervisor_;
  double rest_speed_;
  PipelineState pipeline_{};
  JointArray last_output_{};
  int64_t ticks_ = 0, missed_ = 0, allocations_ = -1, minor_faults_ = 0;
  StateMail state_{};
  CommandMail command_{};
  ClearMail clear_{};
  rt::LatestValue<StateMail> state_in_;
  rt::LatestValue<CommandMail> command_in_;
  rt::LatestValue<ClearMail> clear_in_;
  rt::LatestValue<LoopOutput> output_;
  rt::Wakeup output_ready_;
  rt::LatencyHistogram wakeup_us_, compute_us_;
};

}  // namespace ddpgfd::safety
