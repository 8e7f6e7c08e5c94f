#include "msgs/robot_bus_watch.h"

#include "common/time.h"

namespace ddpgfd::msgs {

using ddpgfd_msgs::robot_state_t;
using ddpgfd_msgs::safety_status_t;
using ddpgfd_msgs::scene_state_t;

RobotBusWatch::Keys LoadWatchKeys(const std::string& key_file) {
  RobotBusWatch::Keys keys;
  keys.safety = RoleKey(key_file, "safety");
  keys.driver = RoleKey(key_file, "driver");
  keys.operator_key = RoleKey(key_file, "operator");
  return keys;
}

RobotBusWatch::RobotBusWatch(bus::Bus& bus, const Keys& keys)
    : status_receiver_(bus::kSafetyStatus.name, keys.safety, {}, &status_counters_),
      state_receiver_(bus::kRobotState.name, keys.driver, {}, &state_counters_),
      scene_receiver_(bus::kSceneState.name, keys.driver, {}, &scene_counters_),
      scene_operator_receiver_(bus::kSceneState.name, keys.operator_key, {}, &scene_operator_counters_) {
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
  subscriptions_.push_back(bus.Subscribe<scene_state_t>(bus::kSceneState, [this](const scene_state_t& m) {
    // The twin's scene (driver key) or a calibration tool's (operator key);
    // the MAC says which, so only the matching receiver's guard sees it.
    const bool by_driver = m.source == scene_state_t::SOURCE_TWIN;
    if (!(by_driver ? scene_receiver_ : scene_operator_receiver_).Accept(m, NowUtime())) return;
    MutexLock lock(mutex_);
    scene_ = m;
    changed_.notify_all();
  }));
}

RobotBusWatch::~RobotBusWatch() { subscriptions_.clear(); }

std::optional<safety_status_t> RobotBusWatch::status() const {
  MutexLock lock(mutex_);
  return status_;
}

std::optional<robot_state_t> RobotBusWatch::state() const {
  MutexLock lock(mutex_);
  return state_;
}

std::optional<scene_state_t> RobotBusWatch::scene() const {
  MutexLock lock(mutex_);
  return scene_;
}

std::optional<safety_status_t> RobotBusWatch::WaitForStatus(const std::function<bool(const safety_status_t&)>& done,
                                                            std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  MutexLock lock(mutex_);
  while (!(status_ && done(*status_))) {
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    lock.WaitUntil(changed_, deadline);
  }
  return status_;
}

std::optional<robot_state_t> RobotBusWatch::WaitForState(int64_t after_seq, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  MutexLock lock(mutex_);
  while (!(state_ && state_->seq > after_seq)) {
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    lock.WaitUntil(changed_, deadline);
  }
  return state_;
}

std::optional<scene_state_t> RobotBusWatch::WaitForScene(const std::function<bool(const scene_state_t&)>& done,
                                                         std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  MutexLock lock(mutex_);
  while (!(scene_ && done(*scene_))) {
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    lock.WaitUntil(changed_, deadline);
  }
  return scene_;
}

}  // namespace ddpgfd::msgs
