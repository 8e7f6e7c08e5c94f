#include "robot_driver/command_inbox.h"

#include <utility>

#include "common/bus/channels.h"

namespace ddpgfd::robot_driver {

CommandInbox::CommandInbox(const msgs::Key& safety_key, std::vector<int32_t> safety_ids)
    : receiver_(bus::kRobotCommand.name, safety_key, std::move(safety_ids), &counters_) {}

bool CommandInbox::OnMessage(const ddpgfd_msgs::robot_command_t& m, int64_t now_utime, int64_t now_ns) {
  MutexLock lock(mutex_);
  if (!receiver_.Accept(m, now_utime)) return false;
  ReceivedCommand c;
  c.received_ns = now_ns;
  c.seq = m.seq;
  c.state_seq = m.state_seq;
  c.mode = CommandModeFromWire(m.mode);
  for (size_t j = 0; j < c.qd.size(); ++j) c.qd[j] = m.qd[j];
  mailbox_.Publish(c);
  return true;
}

}  // namespace ddpgfd::robot_driver
