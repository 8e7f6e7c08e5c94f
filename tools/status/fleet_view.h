#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "lcmtypes/ddpgfd_msgs/actor_stats_t.hpp"
#include "lcmtypes/ddpgfd_msgs/learner_stats_t.hpp"
#include "lcmtypes/ddpgfd_msgs/replay_stats_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_state_t.hpp"
#include "lcmtypes/ddpgfd_msgs/safety_status_t.hpp"

namespace ddpgfd::status {

// One process as its telemetry shows it. Numbers a message does not carry
// for its role are -1 (shown as "-").
struct ProcessRow {
  std::string role;  // replay, learner, actor, evaluator, safety, driver
  int64_t id = -1;   // actor / learner id, the gate's or driver's source id
  std::string host;  // "" where the message carries none (the driver)
  int64_t pid = -1;
  double uptime_s = -1;
  double silent_s = 0;   // since its last message
  bool silent = false;   // no message for longer than the view's silence_s
  std::string state;     // acting / waiting / learning / pre-training / HOLD / OK / FAULT(...) ...
  double env_steps_per_s = -1;
  double updates_per_s = -1;
  double ingest_per_s = -1;  // replay: agent transitions stored per second
  double replay_ratio = -1;  // replay: learner updates per agent transition
  int64_t replay_size = -1;
  int64_t weights_version = -2;  // actors and learner (-1: initial weights); -2: none
  int64_t drops = 0;     // messages refused or dropped, all reasons
  std::string note;      // role-specific detail (gate jitter, unacked batches, ...)
};

// The fleet on the buses, from the telemetry each process sends (ACTOR_STATS,
// LEARNER_STATS, REPLAY_STATS at 1 Hz; SAFETY_STATUS at 10 Hz; ROBOT_STATE at
// 1 kHz). A process is one (role, host, pid, id): a restarted process is a new
// row, and the old one shows as silent. Telemetry is not authenticated: text
// is cut to printable bytes, non-finite numbers show as "-" (it is for people
// to look at; no decision rests on it). Pure: the caller passes the times.
class FleetView {
 public:
  explicit FleetView(double silence_s = 5.0) : silence_s_(silence_s) {}

  void Observe(const ddpgfd_msgs::actor_stats_t& m, int64_t now_utime);
  void Observe(const ddpgfd_msgs::learner_stats_t& m, int64_t now_utime);
  void Observe(const ddpgfd_msgs::replay_stats_t& m, int64_t now_utime);
  void Observe(const ddpgfd_msgs::safety_status_t& m, int64_t now_utime);
  void Observe(const ddpgfd_msgs::robot_state_t& m, int64_t now_utime);

  // Rows by role (replay, learner, actor, evaluator, safety, driver), then id, host, pid.
  std::vector<ProcessRow> Rows(int64_t now_utime) const;
  // The `top`-like text: a header line, then one line per process (silent
  // ones say so and for how long).
  std::string Table(int64_t now_utime) const;
  // {"time": ..., "processes": [{...}, ...]} for scripts.
  nlohmann::json Json(int64_t now_utime) const;

 private:
  using Key = std::tuple<int, int64_t, std::string, int64_t>;  // role rank, id, host, pid
  struct Entry {
    ProcessRow row;
    int64_t start_utime = 0;
    int64_t last_heard_utime = 0;
    // For rates computed here (replay ingest, driver state rate).
    int64_t rate_count = -1;
    int64_t rate_utime = 0;
  };
  Entry& Find(const std::string& role, int64_t id, const std::string& host, int64_t pid, int64_t start_utime,
              int64_t now_utime);

  double silence_s_;
  std::map<Key, Entry> entries_;
};

// Text from telemetry made safe to print: printable ASCII only, at most 64 bytes.
std::string Printable(const std::string& text);

}  // namespace ddpgfd::status
