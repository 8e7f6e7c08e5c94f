#pragma once

#include <atomic>
#include <cstdint>
#include <thread>

#include "common/bus/bus.h"
#include "msgs/robot_bus_endpoint.h"
#include "robot_driver/robot_backend.h"

namespace ddpgfd::robot_driver {

// The scene of a backend that owns one (the twin): SCENE_STATE, signed with
// the driver role's key, every period_s and at once when a reset has been
// answered; SCENE_RESET requests from actors (actor role key, any actor id)
// handed to the backend. Off the loop: a thread of its own and the bus's.
class ScenePublisher {
 public:
  ScenePublisher(bus::Bus& bus, const msgs::Key& driver_key, const msgs::Key& actor_key, RobotBackend& backend,
                 int32_t source_id, int64_t session_id, double period_s = 0.2);
  ~ScenePublisher();  // unsubscribes, stops and joins the thread
  ScenePublisher(const ScenePublisher&) = delete;
  ScenePublisher& operator=(const ScenePublisher&) = delete;

  int64_t published() const { return published_.load(std::memory_order_relaxed); }
  const msgs::RobotBusCounters& request_counters() const { return request_counters_; }

 private:
  void Run();

  RobotBackend& backend_;
  bus::Publisher<ddpgfd_msgs::scene_state_t> publisher_;  // this thread's only
  msgs::SignedSender<ddpgfd_msgs::scene_state_t> sender_;
  msgs::RobotBusCounters request_counters_;
  msgs::SignedReceiver<ddpgfd_msgs::scene_reset_t> requests_;
  int64_t period_ns_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> published_{0};
  std::thread thread_;
  bus::Subscription subscription_;  // last: requests arrive once everything exists
};

}  // namespace ddpgfd::robot_driver
