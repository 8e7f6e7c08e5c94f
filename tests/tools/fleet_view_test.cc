// `ddpgfd status`'s model of the fleet: rows from telemetry, rates over
// consecutive messages, silence, restarts, hostile text. Values by hand.
#include "tools/status/fleet_view.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ddpgfd::status {
namespace {

constexpr int64_t kT0 = 1'800'000'000'000'000;  // microseconds since the epoch
constexpr int64_t kS = 1'000'000;

ddpgfd_msgs::actor_stats_t Actor(int32_t id, int32_t pid, bool eval = false) {
  ddpgfd_msgs::actor_stats_t m{};
  m.actor_id = id;
  m.host = "actors-1";
  m.pid = pid;
  m.start_utime = kT0 - 65 * kS;
  m.is_eval = eval;
  m.steps_per_s = 5.5f;
  m.policy_version = 12;
  m.env_steps_total = 300;
  m.dropped_batches = 2;
  m.refused_messages = 3;
  return m;
}

const ProcessRow* RowOf(const std::vector<ProcessRow>& rows, const std::string& role, int64_t pid) {
  for (const auto& r : rows) {
    if (r.role == role && r.pid == pid) return &r;
  }
  return nullptr;
}

TEST(FleetView, RowsComeInRoleOrderWithTheirFields) {
  FleetView view(5.0);
  view.Observe(Actor(2, 202), kT0);
  view.Observe(Actor(1, 201), kT0);
  view.Observe(Actor(0, 300, true), kT0);
  ddpgfd_msgs::learner_stats_t learner{};
  learner.host = "learn";
  learner.pid = 100;
  learner.start_utime = kT0 - 3 * 3600 * kS - 120 * kS;
  learner.updates_per_s = 210.0f;
  learner.policy_version = 40;
  learner.pretraining = false;
  view.Observe(learner, kT0);
  ddpgfd_msgs::replay_stats_t replay{};
  replay.host = "learn";
  replay.pid = 99;
  replay.size = 5000;
  replay.replay_ratio = 39.5f;
  replay.dropped_messages_total = 4;
  replay.refused_requests_total = 1;
  view.Observe(replay, kT0);
  const auto rows = view.Rows(kT0 + kS);
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[0].role, "replay");
  EXPECT_EQ(rows[1].role, "learner");
  EXPECT_EQ(rows[2].role, "actor");
  EXPECT_EQ(rows[2].id, 1);
  EXPECT_EQ(rows[3].id, 2);
  EXPECT_EQ(rows[4].role, "evaluator");
  EXPECT_EQ(rows[0].replay_size, 5000);
  EXPECT_DOUBLE_EQ(rows[0].replay_ratio, 39.5);
  EXPECT_EQ(rows[0].drops, 5);
  EXPECT_EQ(rows[0].ingest_per_s, -1);  // one message: no rate yet
  EXPECT_DOUBLE_EQ(rows[1].updates_per_s, 210.0);
  EXPECT_EQ(rows[1].weights_version, 40);
  EXPECT_EQ(rows[1].state, "learning");
  EXPECT_DOUBLE_EQ(rows[2].uptime_s, 66.0);  // started 65 s before kT0, seen at kT0 + 1 s
  EXPECT_DOUBLE_EQ(rows[2].env_steps_per_s, 5.5);
  EXPECT_EQ(rows[2].drops, 5);  // 2 dropped + 3 refused
  EXPECT_EQ(rows[2].host, "actors-1");
  EXPECT_FALSE(rows[2].silent);

  const std::string table = view.Table(kT0 + kS);
  EXPECT_NE(table.find("ddpgfd status: 5 processes, 0 silent"), std::string::npos) << table;
  EXPECT_NE(table.find("1:06"), std::string::npos) << table;  // the actors' uptime, m:ss
  EXPECT_NE(table.find("3h02"), std::string::npos) << table;  // the learner's: 3 h 2 min 1 s
}

TEST(FleetView, IngestRateOverASecondOrMoreOfTheSendersClock) {
  FleetView view;
  ddpgfd_msgs::replay_stats_t m{};
  m.pid = 1;
  m.utime = kT0;
  m.inserted_total = 100;
  view.Observe(m, kT0);
  m.utime = kT0 + kS / 2;  // too soon: no rate from half a second
  m.inserted_total = 400;
  view.Observe(m, kT0 + kS / 2);
  EXPECT_EQ(view.Rows(kT0 + kS).front().ingest_per_s, -1);
  m.utime = kT0 + 2 * kS;
  m.inserted_total = 700;
  view.Observe(m, kT0 + 2 * kS);
  EXPECT_DOUBLE_EQ(view.Rows(kT0 + 2 * kS).front().ingest_per_s, 300.0);  // (700 - 100) / 2 s
  // A restarted counter (smaller) starts over instead of a negative rate.
  m.utime = kT0 + 3 * kS;
  m.inserted_total = 10;
  view.Observe(m, kT0 + 3 * kS);
  EXPECT_DOUBLE_EQ(view.Rows(kT0 + 3 * kS).front().ingest_per_s, 300.0);
}

TEST(FleetView, ASilentProcessSaysSoAndARestartIsANewRow) {
  FleetView view(5.0);
  view.Observe(Actor(1, 201), kT0);
  view.Observe(Actor(1, 555), kT0 + 4 * kS);  // actor 1 restarted: a new pid
  const auto rows = view.Rows(kT0 + 6 * kS);
  ASSERT_EQ(rows.size(), 2u);
  const ProcessRow* old = RowOf(rows, "actor", 201);
  const ProcessRow* fresh = RowOf(rows, "actor", 555);
  ASSERT_TRUE(old && fresh);
  EXPECT_TRUE(old->silent);
  EXPECT_DOUBLE_EQ(old->silent_s, 6.0);
  EXPECT_FALSE(fresh->silent);  // 2 s
  const std::string table = view.Table(kT0 + 6 * kS);
  EXPECT_NE(table.find("2 processes, 1 silent"), std::string::npos) << table;
  EXPECT_NE(table.find("SILENT 6 s"), std::string::npos) << table;
  const auto json = view.Json(kT0 + 6 * kS);
  ASSERT_EQ(json["processes"].size(), 2u);
  int silent = 0;
  for (const auto& p : json["processes"]) silent += p["silent"].get<bool>() ? 1 : 0;
  EXPECT_EQ(silent, 1);
}

TEST(FleetView, GateAndDriverFromTheRobotBus) {
  FleetView view;
  ddpgfd_msgs::safety_status_t gate{};
  gate.source_id = 1;
  gate.pid = 77;
  const char robot[] = "robot";
  std::copy(robot, robot + 5, gate.host);
  gate.session_id = kT0 - 10 * kS;
  gate.state = ddpgfd_msgs::safety_status_t::STATE_FAULT;
  gate.fault_code = 2;  // FaultCode::kForce
  gate.rejected_mac = 3;
  gate.rejected_replay = 1;
  gate.rejected_start_guard = 2;
  gate.wakeup_p99_us = 61.0f;
  gate.wakeup_max_us = 480.0f;
  gate.realtime = true;
  view.Observe(gate, kT0);
  ddpgfd_msgs::robot_state_t state{};
  state.source_id = 1;
  state.session_id = kT0 - 20 * kS;
  state.mode = ddpgfd_msgs::robot_state_t::MODE_HOLD;
  for (int k = 0; k <= 1000; ++k) {  // 1 kHz for 1 s
    state.seq = 5000 + k;
    state.utime = kT0 + k * 1000;
    view.Observe(state, state.utime);
  }
  const auto rows = view.Rows(kT0 + kS);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].role, "safety");
  EXPECT_EQ(rows[0].state, "FAULT(FORCE)");
  EXPECT_EQ(rows[0].drops, 6);
  EXPECT_NE(rows[0].note.find("jitter p99 61 us, max 480 us"), std::string::npos) << rows[0].note;
  EXPECT_DOUBLE_EQ(rows[0].uptime_s, 11.0);  // its session id is its start time
  EXPECT_EQ(rows[1].role, "driver");
  EXPECT_EQ(rows[1].state, "HOLD");
  EXPECT_EQ(rows[1].note, "state at 1000 Hz");
  EXPECT_EQ(rows[1].pid, -1);  // ROBOT_STATE carries none
}

TEST(FleetView, HostileTelemetryIsShownSafely) {
  FleetView view;
  auto m = Actor(1, 201);
  m.host = "\x1b[2J\x1b]0;evil\x07" + std::string(100, 'h');
  m.steps_per_s = std::numeric_limits<float>::quiet_NaN();
  view.Observe(m, kT0);
  const auto rows = view.Rows(kT0);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].host.find('\x1b'), std::string::npos);
  EXPECT_EQ(rows[0].host.size(), 64u);
  EXPECT_EQ(rows[0].host.substr(0, 10), "[2J]0;evil");
  EXPECT_EQ(rows[0].env_steps_per_s, -1);
  EXPECT_TRUE(view.Json(kT0)["processes"][0]["env_steps_per_s"].is_null());
  EXPECT_EQ(view.Table(kT0).find('\x1b'), std::string::npos);
}

}  // namespace
}  // namespace ddpgfd::status
