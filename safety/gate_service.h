#pragma once

#include <atomic>
#include <cstdint>
#include <thread>

#include "common/bus/bus.h"
#include "common/mutex.h"
#include "common/rt/realtime.h"
#include "msgs/robot_bus_endpoint.h"
#include "safety/gate_config.h"
#include "safety/gate_loop.h"
#include "safety/state_since_clock.h"

namespace ddpgfd::safety {

// The robot bus's keys the gate needs, read from the key file before memory
// is locked.
struct GateKeys {
  msgs::Key driver{}, actor{}, operator_key{}, safety{};
};
GateKeys LoadGateKeys(const std::string& key_file);

// ddpgfd-safety's threads around the loop (DESIGN.md "Safety"):
//  - the transports' I/O threads check and decode AGENT_COMMAND, ROBOT_STATE
//    and SAFETY_CONTROL (msgs/robot_bus_endpoint.h: MAC, allow-list, replay
//    guard, finite values; the agent's and operator's for this gate's session
//    only) into the loop's mailboxes;
//  - the loop thread (SCHED_FIFO rt_priority) runs GateLoop::Run;
//  - the publisher thread, woken by every tick, signs and sends ROBOT_COMMAND
//    and, at status_hz and at once on every change of state, SAFETY_STATUS.
class GateService {
 public:
  GateService(bus::Bus& bus, GateConfig config, const GateKeys& keys, rt::RealtimeReport realtime);
  ~GateService();
  GateService(const GateService&) = delete;
  GateService& operator=(const GateService&) = delete;

  int64_t session_id() const { return session_id_; }
  const rt::RealtimeReport& realtime() const { return realtime_; }
  // The newest status as sent (for the log at stop).
  ddpgfd_msgs::safety_status_t LastStatus() const;

 private:
  void OnState(const ddpgfd_msgs::robot_state_t& m);
  void OnCommand(const ddpgfd_msgs::agent_command_t& m);
  void OnControl(const ddpgfd_msgs::safety_control_t& m);
  void PublishLoop();
  ddpgfd_msgs::safety_status_t MakeStatus(const LoopOutput& o, int64_t wall_now, int64_t mono_now_us);

  bus::Bus& bus_;
  GateConfig config_;
  rt::RealtimeReport realtime_;
  int64_t session_id_;
  GateLoop loop_;
  msgs::RobotBusCounters state_counters_, command_counters_, control_counters_;
  msgs::SignedReceiver<ddpgfd_msgs::robot_state_t> state_receiver_;
  msgs::SignedReceiver<ddpgfd_msgs::agent_command_t> command_receiver_;
  msgs::SignedReceiver<ddpgfd_msgs::safety_control_t> control_receiver_;
  std::atomic<int64_t> other_session_{0}, bad_mode_{0}, commands_taken_{0}, states_taken_{0};
  int64_t command_serial_ = 0, clear_serial_ = 0;  // each written by one I/O thread
  ForceRun force_run_;                             // the state I/O thread's: it sees every state
  rt::LatencyHistogram state_to_command_us_;       // written by the publisher thread
  StateSinceClock state_since_clock_;              // the publisher thread's
  bus::Publisher<ddpgfd_msgs::robot_command_t> command_publisher_;
  bus::Publisher<ddpgfd_msgs::safety_status_t> status_publisher_;
  msgs::SignedSender<ddpgfd_msgs::robot_command_t> command_sender_;
  msgs::SignedSender<ddpgfd_msgs::safety_status_t> status_sender_;
  mutable Mutex last_status_mutex_;  // the publisher thread (not real-time) and LastStatus()
  ddpgfd_msgs::safety_status_t last_status_ GUARDED_BY(last_status_mutex_){};
  std::atomic<bool> stop_{false};
  std::thread loop_thread_, publisher_thread_;
  std::vector<bus::Subscription> subscriptions_;
};

}  // namespace ddpgfd::safety
