#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <optional>

#include "common/bus/bus.h"
#include "common/mutex.h"
#include "msgs/robot_bus_endpoint.h"

namespace ddpgfd::msgs {

// The robot bus as an agent or a tool sees it: the newest authentic
// SAFETY_STATUS (safety key), ROBOT_STATE (driver key) and SCENE_STATE
// (driver key -- the twin -- or operator key -- a calibration tool), for the
// robot actor, the operator's clear and the demo agent. Forged or replayed
// messages are dropped like the gate drops them, and counted.
class RobotBusWatch {
 public:
  struct Keys {
    Key safety{}, driver{}, operator_key{};
  };
  RobotBusWatch(bus::Bus& bus, const Keys& keys);
  ~RobotBusWatch();
  RobotBusWatch(const RobotBusWatch&) = delete;
  RobotBusWatch& operator=(const RobotBusWatch&) = delete;

  std::optional<ddpgfd_msgs::safety_status_t> status() const;
  std::optional<ddpgfd_msgs::robot_state_t> state() const;
  std::optional<ddpgfd_msgs::scene_state_t> scene() const;
  // Waits up to `timeout` for a status for which `done` holds; returns it.
  std::optional<ddpgfd_msgs::safety_status_t> WaitForStatus(
      const std::function<bool(const ddpgfd_msgs::safety_status_t&)>& done, std::chrono::milliseconds timeout);
  // Waits up to `timeout` for a state newer than `after_seq`.
  std::optional<ddpgfd_msgs::robot_state_t> WaitForState(int64_t after_seq, std::chrono::milliseconds timeout);
  // Waits up to `timeout` for a scene for which `done` holds; returns it.
  std::optional<ddpgfd_msgs::scene_state_t> WaitForScene(
      const std::function<bool(const ddpgfd_msgs::scene_state_t&)>& done, std::chrono::milliseconds timeout);

  const RobotBusCounters& state_counters() const { return state_counters_; }
  const RobotBusCounters& scene_counters() const { return scene_counters_; }

 private:
  RobotBusCounters status_counters_, state_counters_, scene_counters_, scene_operator_counters_;
  SignedReceiver<ddpgfd_msgs::safety_status_t> status_receiver_;
  SignedReceiver<ddpgfd_msgs::robot_state_t> state_receiver_;
  SignedReceiver<ddpgfd_msgs::scene_state_t> scene_receiver_, scene_operator_receiver_;
  mutable Mutex mutex_;
  std::condition_variable changed_;
  std::optional<ddpgfd_msgs::safety_status_t> status_ GUARDED_BY(mutex_);
  std::optional<ddpgfd_msgs::robot_state_t> state_ GUARDED_BY(mutex_);
  std::optional<ddpgfd_msgs::scene_state_t> scene_ GUARDED_BY(mutex_);
  std::vector<bus::Subscription> subscriptions_;
};

// The three keys a watch needs from a robot-bus key file (throws StartupError naming it).
RobotBusWatch::Keys LoadWatchKeys(const std::string& key_file);

}  // namespace ddpgfd::msgs
