#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "lcmtypes/ddpgfd_msgs/agent_command_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_command_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_state_t.hpp"
#include "lcmtypes/ddpgfd_msgs/safety_control_t.hpp"
#include "lcmtypes/ddpgfd_msgs/safety_status_t.hpp"
#include "lcmtypes/ddpgfd_msgs/scene_reset_t.hpp"
#include "lcmtypes/ddpgfd_msgs/scene_state_t.hpp"
#include "msgs/robot_bus_messages.h"

namespace ddpgfd::msgs {

// Both ends of an authenticated robot-bus stream (DESIGN.md "Safety"): the
// sender stamps source, session, seq and time and signs; the receiver takes
// a message only from an allow-listed source, with a MAC made with the
// role's key, finite values, and a seq/session/time the replay guard
// accepts. Everything else is dropped and counted by reason -- never an
// error, a fault or a stall. Runs on I/O threads (the MAC check encodes
// into a temporary buffer), never in a real-time loop.

// Finite values: the checks a receiver makes before looking at a message.
inline bool FiniteValues(const ddpgfd_msgs::agent_command_t& m) {
  return std::all_of(std::begin(m.qd), std::end(m.qd), [](double x) { return std::isfinite(x); });
}
inline bool FiniteValues(const ddpgfd_msgs::robot_command_t& m) {
  return std::all_of(std::begin(m.qd), std::end(m.qd), [](double x) { return std::isfinite(x); });
}
inline bool FiniteValues(const ddpgfd_msgs::robot_state_t& m) {
  auto finite = [](const auto& a) { return std::all_of(std::begin(a), std::end(a), [](double x) { return std::isfinite(x); }); };
  return finite(m.q) && finite(m.qd) && finite(m.tau) && finite(m.tau_ext) && finite(m.f_ext);
}
inline bool FiniteValues(const ddpgfd_msgs::safety_status_t&) { return true; }
inline bool FiniteValues(const ddpgfd_msgs::safety_control_t&) { return true; }
inline bool FiniteValues(const ddpgfd_msgs::scene_reset_t&) { return true; }
// A scene's pose: finite, the quaternion of unit length (within 1e-3).
inline bool FiniteValues(const ddpgfd_msgs::scene_state_t& m) {
  auto finite = [](const auto& a) { return std::all_of(std::begin(a), std::end(a), [](double x) { return std::isfinite(x); }); };
  if (!finite(m.socket_pos) || !finite(m.socket_quat)) return false;
  double n = 0;
  for (double x : m.socket_quat) n += x * x;
  return std::abs(n - 1.0) < 2e-3;
}

// Drops by reason. Written by one I/O thread, read by any (relaxed).
struct RobotBusCounters {
  std::atomic<int64_t> accepted{0};
  std::atomic<int64_t> mac{0};          // the MAC is not the role's
  std::atomic<int64_t> source{0};       // source not allow-listed
  std::atomic<int64_t> replay{0};       // seq not above the last accepted
  std::atomic<int64_t> old_session{0};  // an older session of a known source
  std::atomic<int64_t> clock_skew{0};   // utime more than max_skew from ours
  std::atomic<int64_t> nan{0};          // a non-finite value
  std::atomic<int64_t> too_many_sources{0};
  std::atomic<int64_t> skipped{0};      // seq numbers skipped between accepted messages of a session
};

template <typename T>
class SignedReceiver {
 public:
  // `allowed_sources` empty: any source id (the key alone decides).
  SignedReceiver(std::string channel, const Key& key, std::vector<int32_t> allowed_sources, RobotBusCounters* counters,
                 int64_t max_skew_us = 100'000)
      : channel_(std::move(channel)), key_(key), allowed_(std::move(allowed_sources)), counters_(counters),
        guard_(max_skew_us) {}

  // True when `m` is authentic and new; counts it either way.
  bool Accept(const T& m, int64_t now_utime) {
    auto drop = [](std::atomic<int64_t>& c) {
      c.fetch_add(1, std::memory_order_relaxed);
      return false;
    };
    if (!allowed_.empty() && std::find(allowed_.begin(), allowed_.end(), m.source_id) == allowed_.end()) {
      return drop(counters_->source);
    }
    if (!MessageMacMatches(m, channel_, key_)) return drop(counters_->mac);
    if (!FiniteValues(m)) return drop(counters_->nan);
    switch (guard_.Check(m.source_id, m.session_id, m.seq, m.utime, now_utime)) {
      case ReplayGuard::Verdict::kAccepted: break;
      case ReplayGuard::Verdict::kReplayed: return drop(counters_->replay);
      case ReplayGuard::Verdict::kOldSession: return drop(counters_->old_session);
      case ReplayGuard::Verdict::kClockSkew: return drop(counters_->clock_skew);
      case ReplayGuard::Verdict::kTooManySources: return drop(counters_->too_many_sources);
    }
    counters_->accepted.fetch_add(1, std::memory_order_relaxed);
    counters_->skipped.fetch_add(guard_.last_skipped(), std::memory_order_relaxed);
    return true;
  }

 private:
  std::string channel_;
  Key key_;
  std::vector<int32_t> allowed_;
  RobotBusCounters* counters_;
  ReplayGuard guard_;
};

// Stamps and signs a stream's messages: one per publishing thread.
template <typename T>
class SignedSender {
 public:
  SignedSender(std::string channel, const Key& key, int32_t source_id, int64_t session_id)
      : channel_(std::move(channel)), key_(key), source_id_(source_id), session_id_(session_id) {}

  void Stamp(T& m, int64_t utime) {
    m.utime = utime;
    m.seq = ++seq_;
    m.source_id = source_id_;
    m.session_id = session_id_;
    SignMessage(m, channel_, key_);
  }
  int64_t session_id() const { return session_id_; }

 private:
  std::string channel_;
  Key key_;
  int32_t source_id_;
  int64_t session_id_;
  int64_t seq_ = 0;
};

}  // namespace ddpgfd::msgs
