#include "tools/status/fleet_view.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "safety/gate_supervisor.h"

namespace ddpgfd::status {

namespace {

int RoleRank(const std::string& role) {
  static const char* const kOrder[] = {"replay", "learner", "actor", "evaluator", "safety", "driver"};
  for (int i = 0; i < 6; ++i) {
    if (role == kOrder[i]) return i;
  }
  return 6;
}

// A telemetry number as shown: non-finite or absurd values as -1 ("-").
double Shown(double v) { return std::isfinite(v) && std::fabs(v) < 1e15 ? v : -1.0; }

// Recomputed at most once a second from a counter in consecutive messages
// (utime of the sender): the rate over that second; keeps the last one.
void UpdateRate(int64_t count, int64_t utime, int64_t* rate_count, int64_t* rate_utime, double* rate) {
  if (*rate_count < 0 || count < *rate_count || utime < *rate_utime) {
    *rate_count = count;
    *rate_utime = utime;
    return;
  }
  const double dt = static_cast<double>(utime - *rate_utime) * 1e-6;
  if (dt < 0.9) return;
  *rate = static_cast<double>(count - *rate_count) / dt;
  *rate_count = count;
  *rate_utime = utime;
}

std::string Num(double v, int decimals) { return v < 0 ? "-" : fmt::format("{:.{}f}", v, decimals); }

std::string Duration(double s) {
  if (s < 0) return "-";
  const auto t = static_cast<int64_t>(s);
  if (t < 3600) return fmt::format("{}:{:02}", t / 60, t % 60);
  return fmt::format("{}h{:02}", t / 3600, (t % 3600) / 60);
}

const char* DriverModeName(int8_t mode) {
  switch (mode) {
    case ddpgfd_msgs::robot_state_t::MODE_IDLE: return "IDLE";
    case ddpgfd_msgs::robot_state_t::MODE_VELOCITY: return "VELOCITY";
    case ddpgfd_msgs::robot_state_t::MODE_HOLD: return "HOLD";
    case ddpgfd_msgs::robot_state_t::MODE_FAULT: return "FAULT";
    default: return "?";
  }
}

}  // namespace

std::string Printable(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (out.size() >= 64) break;
    if (c >= 0x20 && c < 0x7f) out.push_back(c);
  }
  return out;
}

FleetView::Entry& FleetView::Find(const std::string& role, int64_t id, const std::string& host, int64_t pid,
                                  int64_t start_utime, int64_t now_utime) {
  const std::string shown_host = Printable(host);
  Entry& e = entries_[Key{RoleRank(role), id, shown_host, pid}];
  e.row.role = role;
  e.row.id = id;
  e.row.host = shown_host;
  e.row.pid = pid;
  e.start_utime = start_utime;
  e.last_heard_utime = now_utime;
  return e;
}

void FleetView::Observe(const ddpgfd_msgs::actor_stats_t& m, int64_t now_utime) {
  Entry& e = Find(m.is_eval ? "evaluator" : "actor", m.actor_id, m.host, m.pid, m.start_utime, now_utime);
  ProcessRow& r = e.row;
  r.state = m.waiting ? "waiting" : "acting";
  r.env_steps_per_s = Shown(m.steps_per_s);
  r.weights_version = m.policy_version;
  r.drops = m.dropped_batches + m.refused_messages;
  r.note = m.is_eval ? fmt::format("{} steps, {} episodes", m.env_steps_total, m.episodes_total)
                     : fmt::format("{} steps, {} unacked", m.env_steps_total, m.unacked_batches);
}

void FleetView::Observe(const ddpgfd_msgs::learner_stats_t& m, int64_t now_utime) {
  Entry& e = Find("learner", m.learner_id, m.host, m.pid, m.start_utime, now_utime);
  ProcessRow& r = e.row;
  r.state = m.pretraining ? "pre-training" : "learning";
  r.updates_per_s = Shown(m.updates_per_s);
  r.weights_version = m.policy_version;
  r.note = fmt::format("{} updates, critic loss {:.3g}", m.learner_step, Shown(m.critic_loss));
}

void FleetView::Observe(const ddpgfd_msgs::replay_stats_t& m, int64_t now_utime) {
  Entry& e = Find("replay", -1, m.host, m.pid, m.start_utime, now_utime);
  ProcessRow& r = e.row;
  r.state = m.inserts_blocked ? "holding actors" : (m.samples_blocked ? "holding learner" : "serving");
  UpdateRate(m.inserted_total, m.utime, &e.rate_count, &e.rate_utime, &r.ingest_per_s);
  r.replay_ratio = Shown(m.replay_ratio);
  r.replay_size = m.size;
  r.drops = m.dropped_messages_total + m.refused_requests_total + m.rejected_priorities_total +
            m.mismatched_batches_total + m.log_failures_total;
  r.note = fmt::format("{} demos, {} skipped", m.num_demos, m.skipped_batches_total);
}

void FleetView::Observe(const ddpgfd_msgs::safety_status_t& m, int64_t now_utime) {
  const auto* host = reinterpret_cast<const char*>(m.host);
  const std::string host_name(host, strnlen(host, sizeof(m.host)));
  Entry& e = Find("safety", m.source_id, host_name, m.pid, m.session_id, now_utime);
  ProcessRow& r = e.row;
  const auto state = static_cast<safety::GateState>(m.state);
  r.state = safety::StateName(state);
  if (state == safety::GateState::kFault) {
    std::string name = safety::FaultName(static_cast<safety::FaultCode>(m.fault_code));
    if (name.rfind("FAULT_", 0) == 0) name = name.substr(6);
    r.state += "(" + name + ")";
  }
  r.drops = m.rejected_mac + m.rejected_source + m.rejected_replay + m.rejected_old_session + m.rejected_clock_skew +
            m.rejected_nan + m.rejected_malformed + m.rejected_start_guard;
  r.note = fmt::format("jitter p99 {} us, max {} us, {} missed ticks{}", Num(Shown(m.wakeup_p99_us), 0),
                       Num(Shown(m.wakeup_max_us), 0), m.missed_ticks, m.realtime ? "" : ", NOT real-time");
}

void FleetView::Observe(const ddpgfd_msgs::robot_state_t& m, int64_t now_utime) {
  Entry& e = Find("driver", m.source_id, "", -1, m.session_id, now_utime);
  ProcessRow& r = e.row;
  r.state = DriverModeName(m.mode);
  double hz = -1;
  const int64_t before = e.rate_count;
  UpdateRate(m.seq, m.utime, &e.rate_count, &e.rate_utime, &hz);
  if (e.rate_count != before && hz >= 0) r.note = fmt::format("state at {:.0f} Hz", hz);
}

std::vector<ProcessRow> FleetView::Rows(int64_t now_utime) const {
  std::vector<ProcessRow> rows;
  for (const auto& [key, e] : entries_) {
    ProcessRow r = e.row;
    r.uptime_s = e.start_utime > 0 ? static_cast<double>(now_utime - e.start_utime) * 1e-6 : -1.0;
    r.silent_s = static_cast<double>(now_utime - e.last_heard_utime) * 1e-6;
    r.silent = r.silent_s > silence_s_;
    rows.push_back(std::move(r));
  }
  return rows;
}

std::string FleetView::Table(int64_t now_utime) const {
  const std::vector<ProcessRow> rows = Rows(now_utime);
  int silent = 0;
  for (const auto& r : rows) silent += r.silent ? 1 : 0;
  std::string out = fmt::format("ddpgfd status: {} processes, {} silent\n", rows.size(), silent);
  out += fmt::format("{:<9} {:>4} {:<16} {:>7} {:>7} {:<22} {:>8} {:>8} {:>8} {:>6} {:>9} {:>7} {:>6}  {}\n", "ROLE",
                     "ID", "HOST", "PID", "UPTIME", "STATE", "STEPS/S", "UPD/S", "INGEST/S", "RATIO", "SIZE",
                     "WEIGHTS", "DROPS", "NOTE");
  for (const auto& r : rows) {
    const std::string state = r.silent ? fmt::format("SILENT {:.0f} s", r.silent_s) : r.state;
    out += fmt::format("{:<9} {:>4} {:<16} {:>7} {:>7} {:<22} {:>8} {:>8} {:>8} {:>6} {:>9} {:>7} {:>6}  {}\n", r.role,
                       r.id < 0 ? "-" : std::to_string(r.id), r.host.empty() ? "-" : r.host.substr(0, 16),
                       r.pid < 0 ? "-" : std::to_string(r.pid), Duration(r.uptime_s), state.substr(0, 22),
                       Num(r.env_steps_per_s, 1), Num(r.updates_per_s, 1), Num(r.ingest_per_s, 1),
                       Num(r.replay_ratio, 1), r.replay_size < 0 ? "-" : std::to_string(r.replay_size),
                       r.weights_version < -1 ? "-" : std::to_string(r.weights_version), r.drops, r.note);
  }
  return out;
}

nlohmann::json FleetView::Json(int64_t now_utime) const {
  nlohmann::json processes = nlohmann::json::array();
  auto number = [](double v) { return v < 0 ? nlohmann::json(nullptr) : nlohmann::json(v); };
  for (const auto& r : Rows(now_utime)) {
    processes.push_back({{"role", r.role},
                         {"id", r.id < 0 ? nlohmann::json(nullptr) : nlohmann::json(r.id)},
                         {"host", r.host.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.host)},
                         {"pid", r.pid < 0 ? nlohmann::json(nullptr) : nlohmann::json(r.pid)},
                         {"uptime_s", number(r.uptime_s)},
                         {"silent", r.silent},
                         {"silent_s", r.silent_s},
                         {"state", r.state},
                         {"env_steps_per_s", number(r.env_steps_per_s)},
                         {"updates_per_s", number(r.updates_per_s)},
                         {"ingest_per_s", number(r.ingest_per_s)},
                         {"replay_ratio", number(r.replay_ratio)},
                         {"replay_size", r.replay_size < 0 ? nlohmann::json(nullptr) : nlohmann::json(r.replay_size)},
                         {"weights_version",
                          r.weights_version < -1 ? nlohmann::json(nullptr) : nlohmann::json(r.weights_version)},
                         {"drops", r.drops},
                         {"note", r.note}});
  }
  return {{"utime", now_utime}, {"processes", processes}};
}

}  // namespace ddpgfd::status
