#include "robot_driver/state_publisher.h"

#include <spdlog/spdlog.h>

#include "common/bus/channels.h"

namespace ddpgfd::robot_driver {

ddpgfd_msgs::robot_state_t ToStateMessage(const StateSample& s) {
  ddpgfd_msgs::robot_state_t m{};
  m.mode = static_cast<int8_t>(s.mode);
  for (size_t j = 0; j < kJoints; ++j) {
    m.q[j] = s.reading.q[j];
    m.qd[j] = s.reading.qd[j];
    m.tau[j] = s.reading.tau[j];
    m.tau_ext[j] = s.reading.tau_ext[j];
  }
  for (size_t i = 0; i < s.reading.f_ext.size(); ++i) m.f_ext[i] = s.reading.f_ext[i];
  return m;
}

StatePublisher::StatePublisher(bus::Bus& bus, const msgs::Key& driver_key, int32_t source_id, int64_t session_id)
    : publisher_(bus.MakePublisher(bus::kRobotState)),
      sender_(bus::kRobotState.name, driver_key, source_id, session_id),
      thread_([this] { Run(); }) {}

StatePublisher::~StatePublisher() {
  stop_.store(true, std::memory_order_release);
  wakeup_.Notify();
  if (thread_.joinable()) thread_.join();
}

void StatePublisher::Run() {
  StateSample sample;
  while (!stop_.load(std::memory_order_acquire)) {
    // The timeout only bounds how long a stop waits when the loop is gone.
    wakeup_.Wait(100);
    if (!mailbox_.TakeNewest(&sample)) continue;
    ddpgfd_msgs::robot_state_t m = ToStateMessage(sample);
    sender_.Stamp(m, sample.utime);
    if (Status s = publisher_.Publish(m); s.ok()) {
      published_.fetch_add(1, std::memory_order_relaxed);
    } else {
      // Counted, logged at the 1st, 2nd, 4th, ... failure: a dead network must not flood the log.
      const int64_t n = publish_errors_.fetch_add(1, std::memory_order_relaxed) + 1;
      if ((n & (n - 1)) == 0) spdlog::warn("ROBOT_STATE: {} ({} failed so far)", s.message(), n);
    }
  }
}

}  // namespace ddpgfd::robot_driver
