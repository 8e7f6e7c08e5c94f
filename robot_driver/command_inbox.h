#pragma once

#include <cstdint>
#include <vector>

#include "common/mutex.h"
#include "common/rt/latest_value.h"
#include "lcmtypes/ddpgfd_msgs/robot_command_t.hpp"
#include "msgs/robot_bus_endpoint.h"
#include "robot_driver/driver_loop.h"

namespace ddpgfd::robot_driver {

// The I/O side of ROBOT_COMMAND: every message is checked by a
// SignedReceiver (the safety role's key, allow-listed source ids, finite
// values, the replay guard; rejections counted by reason) on the bus's
// dispatch thread, never in the loop, and an accepted one is handed to the
// loop as a fixed-size ReceivedCommand through a wait-free mailbox, stamped
// with the monotonic time it was accepted (the watchdog's clock).
class CommandInbox {
 public:
  CommandInbox(const msgs::Key& safety_key, std::vector<int32_t> safety_ids);

  // I/O thread: `now_utime` (wall clock, for the replay guard's skew check)
  // and `now_ns` (CLOCK_MONOTONIC, the receive time). True when accepted.
  bool OnMessage(const ddpgfd_msgs::robot_command_t& m, int64_t now_utime, int64_t now_ns) EXCLUDES(mutex_);

  // The loop's end of the mailbox (its only reader).
  rt::LatestValue<ReceivedCommand>& mailbox() { return mailbox_; }
  const msgs::RobotBusCounters& counters() const { return counters_; }

 private:
  // The mailbox has one writer at a time: LCM dispatches on one thread, but
  // the in-process transport calls handlers on each publisher's thread.
  // Never held by the loop.
  Mutex mutex_;
  msgs::SignedReceiver<ddpgfd_msgs::robot_command_t> receiver_ GUARDED_BY(mutex_);
  msgs::RobotBusCounters counters_;
  rt::LatestValue<ReceivedCommand> mailbox_;
};

}  // namespace ddpgfd::robot_driver
