#include "tools/robot/gate_watch.h"

#include "common/time.h"

namespace ddpgfd::robot_tools {

using ddpgfd_msgs::robot_state_t;
using ddpgfd_msgs::safety_status_t;

GateWatch::GateWatch(bus::Bus& bus, const msgs::Key& safety_key, const msgs::Key& driver_key)
    : status_receiver_(bus::kSafetyStatus.name, safety_key, {}, &status_counters_),
      state_receiver_(bus::kRobotState.name, driver_key, {}, &state_counters_) {
  subscriptions_.push_back(bus.Subscribe<safety_status_t>(bus::kSafetyStatus, [this](const safety_status_t& m) {
    if (!status_receiver_.Accept(m, NowUtime())) return;
    MutexLock lock(mutex_);
    status_ = m;
    changed_.notify_all();
  }));
  subscriptions_.push_back(bus.Subscribe<robot_state_t>(bus::kRobotState, [this](const robot_state_t& m) {
    if (!state_receiver_.Accept(m, NowUtime())) return;
    MutexLock lock(mutex_);
    state_ = m;
    changed_.notify_all();
  }));
}

GateWatch::~GateWatch() { subscriptions_.clear(); }

std::optional<safety_status_t> GateWatch::status() const {
  MutexLock lock(mutex_);
  return status_;
}

std::optional<robot_state_t> GateWatch::state() const {
  MutexLock lock(mutex_);
  return state_;
}

std::optional<safety_status_t> GateWatch::WaitForStatus(const std::function<bool(const safety_status_t&)>& done,
                                                        std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  MutexLock lock(mutex_);
  while (!(status_ && done(*status_))) {
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    lock.WaitUntil(changed_, deadline);
  }
  return status_;
}

std::optional<robot_state_t> GateWatch::WaitForState(int64_t after_seq, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  MutexLock lock(mutex_);
  while (!(state_ && state_->seq > after_seq)) {
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    lock.WaitUntil(changed_, deadline);
  }
  return state_;
}

}  // namespace ddpgfd::robot_tools
