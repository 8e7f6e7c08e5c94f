#include "safety/gate_loop.h"

#include <algorithm>
#include <cmath>

#include "common/rt/periodic_ticker.h"
#include "common/rt/realtime.h"

namespace ddpgfd::safety {

GateLoop::GateLoop(const GateConfig& config)
    : limits_(config.Limits()), force_(config.force), box_(config.Cartesian()),
      supervisor_(config.Supervisor(), limits_), rest_speed_(config.rest_speed) {}

void GateLoop::Tick(int64_t now_us) {
  // The newest of each input; an input with nothing new keeps the last one
  // (the supervisor judges its age).
  state_in_.TakeNewest(&state_);
  command_in_.TakeNewest(&command_);
  clear_in_.TakeNewest(&clear_);
  const RobotStateInput& s = state_.state;
  TickInput in;
  in.now_us = now_us;
  in.state = s;
  in.command = command_.command;
  in.clear_serial = clear_.serial;
  const Decision d = supervisor_.Tick(in);

  JointArray out{};
  std::array<bool, kJoints> limited{};
  if (!d.run_pipeline) {
    pipeline_ = PipelineState{};  // no state yet: nothing moves
  } else if (d.hold_last_output) {
    out = last_output_;  // state 3..10 ms old: keep going as commanded, count the gap
  } else {
    if (d.reseed_motion) {
      // The driver is holding (or faulted), not following the gate: the rate
      // limiter starts again from the arm's measured motion, so commanding
      // resumes without a jump.
      for (size_t j = 0; j < kJoints; ++j) pipeline_.motion.v[j] = std::clamp(s.qd[j], -limits_.v_max[j], limits_.v_max[j]);
      pipeline_.motion.a = JointArray{};
    }
    PipelineInput p;
    p.q = s.q;
    p.tau_ext = s.tau_ext;
    p.u_agent = d.u_agent;
    p.agent_active = d.agent_active;
    const PipelineOutput po = Step(p, limits_, force_, box_, pipeline_);
    supervisor_.ReportPipelineFault(po.fault, now_us);
    out = po.v;
    if (d.agent_active) {
      for (size_t j = 0; j < kJoints; ++j) limited[j] = std::abs(out[j] - d.u_agent[j]) > 1e-9;
    }
  }
  last_output_ = out;

  LoopOutput o;
  o.tick = ++ticks_;
  o.tick_us = now_us;
  o.state_seq = s.seq;
  o.state_utime = state_.utime;
  o.state = supervisor_.state();
  o.fault = supervisor_.fault();
  o.state_since_us = supervisor_.state_since_us();
  o.mode = CommandMode(o.state, out, rest_speed_);
  o.qd = out;
  o.velocity_limited = limited;
  o.counters = supervisor_.counters();
  o.missed_ticks = missed_;
  o.allocations = allocations_;
  o.minor_faults = minor_faults_;
  output_.Publish(o);
  output_ready_.Notify();
}

void GateLoop::Run(const std::atomic<bool>& stop) {
  rt::PeriodicTicker ticker(1'000'000);
  const int64_t faults_at_start = rt::ThreadMinorFaults();
  const int64_t allocations_at_start = rt::ThreadAllocations();
  while (!stop.load(std::memory_order_relaxed)) {
    const rt::PeriodicTicker::Tick tick = ticker.Wait();
    missed_ += tick.missed;
    Tick(tick.woke_ns / 1000);
    const int64_t done_ns = rt::MonotonicNs();
    wakeup_us_.Record(tick.lateness_ns / 1000);
    compute_us_.Record((done_ns - tick.woke_ns) / 1000);
    if (ticks_ % 100 == 0) {
      minor_faults_ = rt::ThreadMinorFaults() - faults_at_start;
      const int64_t allocations = rt::ThreadAllocations();
      allocations_ = allocations < 0 ? -1 : allocations - allocations_at_start;
    }
  }
}

}  // namespace ddpgfd::safety
