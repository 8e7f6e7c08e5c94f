#include "tools/robot/operator_clear.h"

#include <cstdio>

#include "common/time.h"
#include "msgs/robot_bus_auth.h"
#include "msgs/robot_bus_endpoint.h"
#include "msgs/robot_bus_watch.h"

namespace ddpgfd::robot_tools {

using ddpgfd_msgs::safety_control_t;
using ddpgfd_msgs::safety_status_t;

int ClearFault(bus::Bus& bus, const ClearOptions& o) {
  const msgs::Key operator_key = msgs::RoleKey(o.key_file, "operator");
  msgs::RobotBusWatch watch(bus, msgs::LoadWatchKeys(o.key_file));
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(o.timeout_s * 1000));
  const auto status = watch.WaitForStatus([](const safety_status_t&) { return true; }, timeout);
  if (!status) {
    std::printf("no SAFETY_STATUS from a gate within %.1f s (is ddpgfd-safety running, on this bus, with this key file?)\n",
                o.timeout_s);
    return 2;
  }
  if (status->state != safety_status_t::STATE_FAULT) {
    std::printf("the gate (session %lld) is not faulted (state %d): nothing to clear\n",
                static_cast<long long>(status->session_id), status->state);
    return 0;
  }
  const int64_t refused_before = status->clears_refused;
  auto publisher = bus.MakePublisher(bus::kSafetyControl);
  msgs::SignedSender<safety_control_t> sender(bus::kSafetyControl.name, operator_key, o.operator_id, NowUtime());
  safety_control_t c{};
  c.gate_session_id = status->session_id;
  c.command = safety_control_t::COMMAND_CLEAR_FAULT;
  sender.Stamp(c, NowUtime());
  if (Status s = publisher.Publish(c); !s.ok()) {
    std::printf("could not send the clear: %s\n", s.message().c_str());
    return 2;
  }
  const auto answer = watch.WaitForStatus(
      [&](const safety_status_t& s) {
        return s.session_id == status->session_id &&
               (s.state != safety_status_t::STATE_FAULT || s.clears_refused > refused_before);
      },
      timeout);
  if (!answer) {
    std::printf("the gate did not answer the clear within %.1f s\n", o.timeout_s);
    return 2;
  }
  if (answer->state == safety_status_t::STATE_FAULT) {
    std::printf("refused: fault %d stays. A clear needs the fault at least 1 s old, fresh robot state, the arm at rest "
                "and the cause gone (docs/SAFETY.md)\n",
                answer->fault_code);
    return 1;
  }
  std::printf("cleared: the gate is in HOLD; the arm moves again on the agent's next command\n");
  return 0;
}

}  // namespace ddpgfd::robot_tools
