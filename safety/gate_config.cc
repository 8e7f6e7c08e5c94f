#include "safety/gate_config.h"

#include <cmath>
#include <utility>

#include "common/error.h"

namespace ddpgfd::safety {

namespace {
int64_t Us(double ms) { return std::llround(ms * 1000.0); }
Vector3 AsVector3(const std::vector<double>& v) { return {v.at(0), v.at(1), v.at(2)}; }
}  // namespace

JointLimits GateConfig::Limits() const {
  JointLimits l = SawyerLimits(velocity_fraction);
  l.a_max.fill(acceleration);
  l.j_max.fill(jerk);
  return l;
}

CartesianLimits GateConfig::Cartesian() const {
  CartesianLimits c;
  c.box_min = AsVector3(box_min);
  c.box_max = AsVector3(box_max);
  c.tool_offset = AsVector3(tool_offset);
  c.speed_cap = speed_cap;
  c.prediction_margin = box_margin;
  return c;
}

SupervisorConfig GateConfig::Supervisor() const {
  SupervisorConfig s;
  s.agent_silence_us = Us(agent_silence_ms);
  s.agent_max_age_us = Us(agent_max_age_ms);
  s.state_hold_us = Us(state_hold_ms);
  s.state_fault_us = Us(state_fault_ms);
  s.loop_stall_us = Us(loop_stall_ms);
  s.force_time_us = Us(force_time_ms);
  s.max_force_n = max_force_n;
  for (size_t j = 0; j < kJoints; ++j) s.max_tau_ext[j] = max_tau_ext.at(j);
  s.start_guard_us = Us(start_guard_ms);
  s.fresh_state_before_commands_us = Us(fresh_state_before_commands_ms);
  s.clear_min_fault_age_us = Us(clear_min_fault_age_ms);
  s.rest_speed = rest_speed;
  return s;
}

void RegisterGateConfig(ConfigRegistry& r, GateConfig& c) {
  r.Add("safety.key_file", &c.key_file, "robot-bus key file (roles driver, safety, actor, operator; mode 0600)");
  r.Add("safety.id", &c.id, "this gate's source id on the robot bus");
  r.Add("safety.driver_ids", &c.driver_ids, "source ids whose ROBOT_STATE is taken (driver key)");
  r.Add("safety.actor_ids", &c.actor_ids, "source ids whose AGENT_COMMAND is taken (actor key)");
  r.Add("safety.operator_ids", &c.operator_ids, "source ids whose SAFETY_CONTROL is taken (operator key; empty: any)");
  r.Add("safety.rt_priority", &c.rt_priority, "SCHED_FIFO priority of the 1 kHz loop (1..98)");
  r.Add("safety.io_priority", &c.io_priority, "SCHED_FIFO priority of the I/O threads (1..rt_priority-1)");
  r.Add("safety.require_realtime", &c.require_realtime, "exit 2 when SCHED_FIFO or mlockall is refused");
  r.Add("safety.status_hz", &c.status_hz, "SAFETY_STATUS rate (also sent at once on every change of state)");
  r.Add("safety.velocity_fraction", &c.velocity_fraction, "joint velocity limit, as a fraction of the URDF's");
  r.Add("safety.acceleration", &c.acceleration, "joint acceleration limit (rad/s^2)");
  r.Add("safety.jerk", &c.jerk, "joint jerk limit (rad/s^3)");
  r.Add("safety.k_a", &c.force.k_a, "u = k_a u_agent + k_f f: weight of the agent's command");
  r.Add("safety.k_f", &c.force.k_f, "weight of the force term (rad/s per N m; 0: off)");
  r.Add("safety.force_deadband", &c.force.deadband, "dead band of the external joint torques (N m)");
  r.Add("safety.force_lowpass_alpha", &c.force.lowpass_alpha, "low-pass of the force term, per tick (0..1]");
  r.Add("safety.box_min", &c.box_min, "the tool point's box, lower corner (m, base frame)");
  r.Add("safety.box_max", &c.box_max, "the tool point's box, upper corner (m, base frame)");
  r.Add("safety.tool_offset", &c.tool_offset, "the tool point in the flange frame (m)");
  r.Add("safety.speed_cap", &c.speed_cap, "tool speed cap (m/s; ISO 10218-1 reduced speed is 0.25)");
  r.Add("safety.box_margin", &c.box_margin, "the stopping point is aimed this far inside the box (m)");
  r.Add("safety.agent_silence_ms", &c.agent_silence_ms, "no agent command for this long: AGENT_STALE");
  r.Add("safety.agent_max_age_ms", &c.agent_max_age_ms, "an agent command older than this: AGENT_STALE");
  r.Add("safety.state_hold_ms", &c.state_hold_ms, "robot state older: hold the last output, count a gap");
  r.Add("safety.state_fault_ms", &c.state_fault_ms, "robot state older: FAULT_STATE_STALE");
  r.Add("safety.loop_stall_ms", &c.loop_stall_ms, "the loop itself slept longer: FAULT_LOOP_STALL");
  r.Add("safety.force_time_ms", &c.force_time_ms, "force over its threshold this long: FAULT_FORCE");
  r.Add("safety.max_force_n", &c.max_force_n, "external force at the flange that faults (N)");
  r.Add("safety.max_tau_ext", &c.max_tau_ext, "external joint torques that fault, per joint (N m)");
  r.Add("safety.start_guard_ms", &c.start_guard_ms, "agent commands refused this long after start");
  r.Add("safety.fresh_state_before_commands_ms", &c.fresh_state_before_commands_ms,
        "and until the robot state has been fresh this long");
  r.Add("safety.clear_min_fault_age_ms", &c.clear_min_fault_age_ms, "a fault clears only when at least this old");
  r.Add("safety.rest_speed", &c.rest_speed, "every joint below this is at rest (rad/s)");
}

void ValidateGateConfig(const GateConfig& c) {
  auto fail = [](const std::string& what) { throw StartupError(what); };
  // Every number finite first: an infinite time would round to nonsense
  // (llround of inf), an infinite threshold would switch a check off.
  const std::pair<const char*, double> numbers[] = {
      {"status_hz", c.status_hz}, {"velocity_fraction", c.velocity_fraction}, {"acceleration", c.acceleration},
      {"jerk", c.jerk}, {"k_a", c.force.k_a}, {"k_f", c.force.k_f}, {"force_deadband", c.force.deadband},
      {"force_lowpass_alpha", c.force.lowpass_alpha}, {"speed_cap", c.speed_cap}, {"box_margin", c.box_margin},
      {"agent_silence_ms", c.agent_silence_ms}, {"agent_max_age_ms", c.agent_max_age_ms},
      {"state_hold_ms", c.state_hold_ms}, {"state_fault_ms", c.state_fault_ms}, {"loop_stall_ms", c.loop_stall_ms},
      {"force_time_ms", c.force_time_ms}, {"max_force_n", c.max_force_n}, {"start_guard_ms", c.start_guard_ms},
      {"fresh_state_before_commands_ms", c.fresh_state_before_commands_ms},
      {"clear_min_fault_age_ms", c.clear_min_fault_age_ms}, {"rest_speed", c.rest_speed}};
  for (const auto& [key, value] : numbers) {
    if (!std::isfinite(value)) fail(std::string("safety.") + key + ": must be a finite number");
  }
  for (const auto* list : {&c.box_min, &c.box_max, &c.tool_offset, &c.max_tau_ext}) {
    for (double v : *list) {
      if (!std::isfinite(v)) fail("safety.box_min / box_max / tool_offset / max_tau_ext: finite numbers only");
    }
  }
  // Times beyond an hour are mistakes, not settings.
  for (double ms : {c.agent_silence_ms, c.agent_max_age_ms, c.state_fault_ms, c.loop_stall_ms, c.force_time_ms,
                    c.start_guard_ms, c.fresh_state_before_commands_ms, c.clear_min_fault_age_ms}) {
    if (ms > 3.6e6) fail("safety.*_ms: at most 3,600,000 (an hour)");
  }
  if (c.state_fault_ms > 1000) fail("safety.state_fault_ms: at most 1000 (a stale state must fault)");
  if (!(c.rest_speed <= 0.1)) fail("safety.rest_speed: at most 0.1 rad/s");
  if (c.key_file.empty()) fail("safety.key_file: not set (the robot bus is authenticated; docs/SAFETY.md)");
  if (c.rt_priority < 1 || c.rt_priority > 98) fail("safety.rt_priority: use 1..98 (99 outranks the kernel's threads)");
  if (c.io_priority < 1 || c.io_priority >= c.rt_priority) fail("safety.io_priority: use 1..rt_priority-1");
  if (c.actor_ids.empty()) fail("safety.actor_ids: empty (no actor could command the arm)");
  if (c.driver_ids.empty()) fail("safety.driver_ids: empty");
  if (!(c.status_hz > 0 && c.status_hz <= 1000)) fail("safety.status_hz: use (0, 1000]");
  if (!(c.velocity_fraction > 0 && c.velocity_fraction <= 1)) fail("safety.velocity_fraction: use (0, 1]");
  if (!(c.acceleration > 0) || !(c.jerk > 0)) fail("safety.acceleration / safety.jerk: must be > 0");
  if (!(c.force.lowpass_alpha > 0 && c.force.lowpass_alpha <= 1)) fail("safety.force_lowpass_alpha: use (0, 1]");
  if (!std::isfinite(c.force.k_a) || !std::isfinite(c.force.k_f) || !(c.force.deadband >= 0)) {
    fail("safety.k_a / safety.k_f / safety.force_deadband: finite numbers, the dead band >= 0");
  }
  for (const auto* list : {&c.box_min, &c.box_max, &c.tool_offset}) {
    if (list->size() != 3) fail("safety.box_min / box_max / tool_offset: 3 numbers each (x, y, z)");
  }
  if (!(c.speed_cap > 0 && c.speed_cap <= 0.25)) fail("safety.speed_cap: use (0, 0.25] m/s (ISO 10218-1 reduced speed)");
  if (!(c.box_margin >= 0)) fail("safety.box_margin: must be >= 0");
  for (size_t i = 0; i < 3; ++i) {
    if (!(c.box_min[i] + 2 * c.box_margin < c.box_max[i])) {
      fail("safety.box_min / safety.box_max: the box is empty on axis " + std::to_string(i));
    }
  }
  if (!(c.state_hold_ms > 0 && c.state_hold_ms < c.state_fault_ms)) fail("safety.state_hold_ms: use (0, state_fault_ms)");
  if (!(c.agent_silence_ms > 0 && c.agent_max_age_ms >= c.agent_silence_ms)) {
    fail("safety.agent_silence_ms / safety.agent_max_age_ms: > 0 and max_age >= silence");
  }
  if (!(c.loop_stall_ms >= 2)) fail("safety.loop_stall_ms: at least 2 (two ticks)");
  if (!(c.force_time_ms >= 0) || !(c.max_force_n > 0)) fail("safety.force_time_ms >= 0, safety.max_force_n > 0");
  if (c.max_tau_ext.size() != kJoints) fail("safety.max_tau_ext: 7 numbers (one per joint)");
  for (double t : c.max_tau_ext) {
    if (!(t > 0)) fail("safety.max_tau_ext: every joint's threshold must be > 0");
  }
  if (!(c.start_guard_ms >= 0 && c.fresh_state_before_commands_ms >= 0 && c.clear_min_fault_age_ms >= 0)) {
    fail("safety.start_guard_ms / fresh_state_before_commands_ms / clear_min_fault_age_ms: must be >= 0");
  }
  if (!(c.rest_speed > 0)) fail("safety.rest_speed: must be > 0");
  if (const std::string problem = c.Limits().Check(); !problem.empty()) fail("safety limits: " + problem);
}

}  // namespace ddpgfd::safety
