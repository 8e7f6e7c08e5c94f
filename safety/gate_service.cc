#include "safety/gate_service.h"

#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <utility>

#include "common/error.h"
#include "common/time.h"
#include "msgs/robot_bus_auth.h"
#include "common/process/process_identity.h"

namespace ddpgfd::safety {

namespace {

using ddpgfd_msgs::agent_command_t;
using ddpgfd_msgs::robot_command_t;
using ddpgfd_msgs::robot_state_t;
using ddpgfd_msgs::safety_control_t;
using ddpgfd_msgs::safety_status_t;

// The pure layer's enums mirror the messages' constants.
static_assert(static_cast<int8_t>(DriverMode::kIdle) == robot_state_t::MODE_IDLE);
static_assert(static_cast<int8_t>(DriverMode::kVelocity) == robot_state_t::MODE_VELOCITY);
static_assert(static_cast<int8_t>(DriverMode::kHold) == robot_state_t::MODE_HOLD);
static_assert(static_cast<int8_t>(DriverMode::kFault) == robot_state_t::MODE_FAULT);
static_assert(static_cast<int8_t>(GateState::kHold) == safety_status_t::STATE_HOLD);
static_assert(static_cast<int8_t>(GateState::kOk) == safety_status_t::STATE_OK);
static_assert(static_cast<int8_t>(GateState::kAgentStale) == safety_status_t::STATE_AGENT_STALE);
static_assert(static_cast<int8_t>(GateState::kFault) == safety_status_t::STATE_FAULT);

int64_t MonotonicUs() { return MonotonicNs() / 1000; }

template <typename A>
void CopyJoints(const A& from, JointArray& to) {
  std::copy(std::begin(from), std::end(from), to.begin());
}

}  // namespace

GateKeys LoadGateKeys(const std::string& key_file) {
  GateKeys k;
  k.driver = msgs::RoleKey(key_file, "driver");
  k.actor = msgs::RoleKey(key_file, "actor");
  k.operator_key = msgs::RoleKey(key_file, "operator");
  k.safety = msgs::RoleKey(key_file, "safety");
  return k;
}

GateService::GateService(bus::Bus& bus, GateConfig config, const GateKeys& keys, rt::RealtimeReport realtime)
    : bus_(bus), config_(std::move(config)), realtime_(std::move(realtime)), session_id_(NowUtime()), loop_(config_),
      state_receiver_(bus::kRobotState.name, keys.driver, config_.driver_ids, &state_counters_),
      command_receiver_(bus::kAgentCommand.name, keys.actor, config_.actor_ids, &command_counters_),
      control_receiver_(bus::kSafetyControl.name, keys.operator_key, config_.operator_ids, &control_counters_),
      force_run_(config_.Supervisor()),
      command_publisher_(bus.MakePublisher(bus::kRobotCommand)),
      status_publisher_(bus.MakePublisher(bus::kSafetyStatus)),
      command_sender_(bus::kRobotCommand.name, keys.safety, config_.id, session_id_),
      status_sender_(bus::kSafetyStatus.name, keys.safety, config_.id, session_id_) {
  rt::ResolveAllocationCounter();
  // Subscribed first: a failure here throws before any thread exists.
  subscriptions_.push_back(bus.Subscribe<robot_state_t>(bus::kRobotState, [this](const robot_state_t& m) { OnState(m); }));
  subscriptions_.push_back(bus.Subscribe<agent_command_t>(bus::kAgentCommand, [this](const agent_command_t& m) { OnCommand(m); }));
  subscriptions_.push_back(bus.Subscribe<safety_control_t>(bus::kSafetyControl, [this](const safety_control_t& m) { OnControl(m); }));
  publisher_thread_ = std::thread([this] { PublishLoop(); });
  loop_thread_ = std::thread([this] {
    // Threads started by a FIFO thread inherit its policy at io_priority;
    // the loop raises itself above the I/O.
    if (realtime_.fifo) {
      const rt::RealtimeReport r = rt::MakeThisThreadFifo(config_.rt_priority);
      if (!r.fifo) spdlog::error("safety loop: {}", r.problem);
    }
    rt::PrefaultStack(size_t{64} * 1024);
    loop_.Run(stop_);
  });
  spdlog::info("safety gate: session {}, realtime={} (FIFO {} / {}, memory {}), actors [{}], drivers [{}]", session_id_,
               realtime_.realtime(), config_.rt_priority, config_.io_priority,
               realtime_.memory_locked ? "locked" : "NOT locked", fmt::join(config_.actor_ids, ", "),
               fmt::join(config_.driver_ids, ", "));
}

GateService::~GateService() {
  subscriptions_.clear();  // no more handlers
  stop_.store(true);
  if (loop_thread_.joinable()) loop_thread_.join();
  if (publisher_thread_.joinable()) publisher_thread_.join();
}

void GateService::OnState(const robot_state_t& m) {
  const int64_t received = MonotonicUs();
  const int64_t wall = NowUtime();
  if (!state_receiver_.Accept(m, wall)) return;
  if (m.mode < robot_state_t::MODE_IDLE || m.mode > robot_state_t::MODE_FAULT) {
    bad_mode_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  StateMail mail;
  RobotStateInput& s = mail.state;
  s.valid = true;
  s.received_us = received;
  s.age_at_receipt_us = wall - m.utime;
  s.seq = m.seq;
  s.mode = static_cast<DriverMode>(m.mode);
  CopyJoints(m.q, s.q);
  CopyJoints(m.qd, s.qd);
  CopyJoints(m.tau_ext, s.tau_ext);
  std::copy(std::begin(m.f_ext), std::end(m.f_ext), s.f_ext.begin());
  force_run_.Observe(&s);
  mail.utime = m.utime;
  loop_.state_mailbox().Publish(mail);
  states_taken_.fetch_add(1, std::memory_order_relaxed);
}

void GateService::OnCommand(const agent_command_t& m) {
  const int64_t received = MonotonicUs();
  const int64_t wall = NowUtime();
  if (!command_receiver_.Accept(m, wall)) return;
  // For another gate's session: an agent left from before this gate started.
  if (m.gate_session_id != session_id_) {
    other_session_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  CommandMail mail;
  AgentCommandInput& c = mail.command;
  c.valid = true;
  c.received_us = received;
  c.age_at_receipt_us = wall - m.utime;
  c.serial = ++command_serial_;
  CopyJoints(m.qd, c.qd);
  loop_.command_mailbox().Publish(mail);
  commands_taken_.fetch_add(1, std::memory_order_relaxed);
}

void GateService::OnControl(const safety_control_t& m) {
  if (!control_receiver_.Accept(m, NowUtime())) return;
  if (m.command != safety_control_t::COMMAND_CLEAR_FAULT) {
    bad_mode_.fetch_add(1, std::memory_order_relaxed);  // an unknown command: malformed
    return;
  }
  if (m.gate_session_id != session_id_) {
    other_session_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  spdlog::warn("safety gate: operator {} asks to clear the fault", m.source_id);
  loop_.clear_mailbox().Publish(ClearMail{++clear_serial_});
}

ddpgfd_msgs::safety_status_t GateService::MakeStatus(const LoopOutput& o, int64_t wall_now, int64_t mono_now_us) {
  safety_status_t s{};
  s.pid = ThisProcess().pid;
  const std::string& host = ThisProcess().host;
  std::copy_n(host.begin(), std::min(host.size(), sizeof(s.host) - 1), s.host);  // NUL-padded: s is zeroed
  s.state = static_cast<int8_t>(o.state);
  s.fault_code = static_cast<int32_t>(o.fault);
  s.state_since_utime = state_since_clock_.Utime(o.state_since_us, wall_now, mono_now_us);
  s.realtime = realtime_.realtime();
  s.rt_priority = realtime_.fifo ? config_.rt_priority : 0;
  s.ticks = o.tick;
  s.missed_ticks = o.missed_ticks;
  s.wakeup_p50_us = static_cast<float>(loop_.wakeup_lateness().Quantile(0.50));
  s.wakeup_p99_us = static_cast<float>(loop_.wakeup_lateness().Quantile(0.99));
  s.wakeup_p999_us = static_cast<float>(loop_.wakeup_lateness().Quantile(0.999));
  s.wakeup_max_us = static_cast<float>(loop_.wakeup_lateness().max_us());
  s.compute_p99_us = static_cast<float>(loop_.compute_time().Quantile(0.99));
  s.state_to_command_p99_us = static_cast<float>(state_to_command_us_.Quantile(0.99));
  s.loop_allocations = o.allocations;
  s.loop_minor_faults = o.minor_faults;
  s.states_accepted = states_taken_.load(std::memory_order_relaxed);
  s.state_gaps = o.counters.state_gaps;
  s.states_missed = state_counters_.skipped.load(std::memory_order_relaxed);
  s.commands_accepted = commands_taken_.load(std::memory_order_relaxed);  // authentic and for this session
  s.commands_missed = command_counters_.skipped.load(std::memory_order_relaxed);
  auto sum = [&](std::atomic<int64_t> msgs::RobotBusCounters::*field) {
    return (state_counters_.*field).load(std::memory_order_relaxed) +
           (command_counters_.*field).load(std::memory_order_relaxed) +
           (control_counters_.*field).load(std::memory_order_relaxed);
  };
  s.rejected_mac = sum(&msgs::RobotBusCounters::mac);
  s.rejected_source = sum(&msgs::RobotBusCounters::source) + sum(&msgs::RobotBusCounters::too_many_sources);
  s.rejected_replay = sum(&msgs::RobotBusCounters::replay);
  s.rejected_old_session = sum(&msgs::RobotBusCounters::old_session);
  s.rejected_clock_skew = sum(&msgs::RobotBusCounters::clock_skew);
  s.rejected_nan = sum(&msgs::RobotBusCounters::nan);
  int64_t malformed = bad_mode_.load(std::memory_order_relaxed);
  for (const char* channel : {bus::kRobotState.name, bus::kAgentCommand.name, bus::kSafetyControl.name}) {
    malformed += bus_.Stats(channel).decode_errors();
  }
  s.rejected_malformed = malformed;
  s.rejected_start_guard = o.counters.rejected_start_guard + other_session_.load(std::memory_order_relaxed);
  s.clears_refused = o.counters.clears_refused;
  std::copy(o.velocity_limited.begin(), o.velocity_limited.end(), std::begin(s.velocity_limited));
  status_sender_.Stamp(s, wall_now);
  return s;
}

void GateService::PublishLoop() {
  const auto status_period_us = static_cast<int64_t>(1e6 / config_.status_hz);
  int64_t last_status_us = 0;
  GateState last_state = GateState::kHold;
  FaultCode last_fault = FaultCode::kNone;
  bool first = true;
  LoopOutput o;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (!loop_.output_ready().Wait(100)) continue;
    if (!loop_.output().TakeNewest(&o)) continue;
    robot_command_t c{};
    c.state_seq = o.state_seq;
    c.mode = static_cast<int8_t>(o.mode);
    std::copy(o.qd.begin(), o.qd.end(), std::begin(c.qd));
    command_sender_.Stamp(c, NowUtime());
    command_publisher_.PublishBestEffort(c);
    const int64_t wall = NowUtime();
    if (o.state_utime > 0) state_to_command_us_.Record(wall - o.state_utime);

    const int64_t mono = MonotonicUs();
    const bool changed = o.state != last_state || o.fault != last_fault;
    if (first || changed || mono - last_status_us >= status_period_us) {
      if (changed || first) {
        spdlog::log(o.state == GateState::kFault ? spdlog::level::err : spdlog::level::info, "safety gate: {}{}{}",
                    StateName(o.state), o.fault == FaultCode::kNone ? "" : " ",
                    o.fault == FaultCode::kNone ? "" : FaultName(o.fault));
      }
      first = false;
      last_state = o.state;
      last_fault = o.fault;
      last_status_us = mono;
      const safety_status_t s = MakeStatus(o, wall, mono);
      status_publisher_.PublishBestEffort(s);
      MutexLock lock(last_status_mutex_);
      last_status_ = s;
    }
  }
}

safety_status_t GateService::LastStatus() const {
  MutexLock lock(last_status_mutex_);
  return last_status_;
}

}  // namespace ddpgfd::safety
