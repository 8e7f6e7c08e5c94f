#pragma once

#include <atomic>
#include <cstdint>
#include <thread>

#include "common/bus/bus.h"
#include "common/rt/latest_value.h"
#include "common/rt/wakeup.h"
#include "lcmtypes/ddpgfd_msgs/robot_state_t.hpp"
#include "msgs/robot_bus_endpoint.h"
#include "robot_driver/driver_loop.h"

namespace ddpgfd::robot_driver {

// The robot_state_t of one sample (unsigned: utime, seq, ids and mac are the sender's).
ddpgfd_msgs::robot_state_t ToStateMessage(const StateSample& sample);

// ROBOT_STATE off the loop: the loop hands each tick's sample to the
// mailbox and notifies; this thread wakes, takes the newest sample, stamps
// and signs it with the driver role's key (SignedSender: source id, session
// id, seq, MAC) and publishes it. Signing and encoding allocate, which is
// why they happen here. Samples superseded before the thread woke are not
// sent (the newest state is what counts).
class StatePublisher {
 public:
  StatePublisher(bus::Bus& bus, const msgs::Key& driver_key, int32_t source_id, int64_t session_id);
  ~StatePublisher();  // stops and joins the thread
  StatePublisher(const StatePublisher&) = delete;
  StatePublisher& operator=(const StatePublisher&) = delete;

  // The loop's end: the mailbox it writes and the wake-up it calls.
  rt::LatestValue<StateSample>& mailbox() { return mailbox_; }
  rt::Wakeup* wakeup() { return &wakeup_; }

  int64_t published() const { return published_.load(std::memory_order_relaxed); }
  int64_t publish_errors() const { return publish_errors_.load(std::memory_order_relaxed); }

 private:
  void Run();

  bus::Publisher<ddpgfd_msgs::robot_state_t> publisher_;  // this thread's only
  msgs::SignedSender<ddpgfd_msgs::robot_state_t> sender_;
  rt::LatestValue<StateSample> mailbox_;
  rt::Wakeup wakeup_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> published_{0}, publish_errors_{0};
  std::thread thread_;  // last: starts once everything above exists
};

}  // namespace ddpgfd::robot_driver
