#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <optional>

#include "common/bus/bus.h"
#include "common/mutex.h"
#include "msgs/robot_bus_endpoint.h"

namespace ddpgfd::robot_tools {

// The robot bus as a tool sees it: the newest authentic SAFETY_STATUS (safety
// key) and ROBOT_STATE (driver key), for the operator's clear and the demo
// agent. Forged or replayed messages are dropped like the gate drops them.
class GateWatch {
 public:
  GateWatch(bus::Bus& bus, const msgs::Key& safety_key, const msgs::Key& driver_key);
  ~GateWatch();
  GateWatch(const GateWatch&) = delete;
  GateWatch& operator=(const GateWatch&) = delete;

  std::optional<ddpgfd_msgs::safety_status_t> status() const;
  std::optional<ddpgfd_msgs::robot_state_t> state() const;
  // Waits up to `timeout` for a status for which `done` holds; returns it.
  std::optional<ddpgfd_msgs::safety_status_t> WaitForStatus(
      const std::function<bool(const ddpgfd_msgs::safety_status_t&)>& done, std::chrono::milliseconds timeout);
  // Waits up to `timeout` for a state newer than `after_seq`.
  std::optional<ddpgfd_msgs::robot_state_t> WaitForState(int64_t after_seq, std::chrono::milliseconds timeout);

 private:
  msgs::RobotBusCounters status_counters_, state_counters_;
  msgs::SignedReceiver<ddpgfd_msgs::safety_status_t> status_receiver_;
  msgs::SignedReceiver<ddpgfd_msgs::robot_state_t> state_receiver_;
  mutable Mutex mutex_;
  std::condition_variable changed_;
  std::optional<ddpgfd_msgs::safety_status_t> status_ GUARDED_BY(mutex_);
  std::optional<ddpgfd_msgs::robot_state_t> state_ GUARDED_BY(mutex_);
  std::vector<bus::Subscription> subscriptions_;
};

}  // namespace ddpgfd::robot_tools
