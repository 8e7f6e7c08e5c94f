#include "tools/robot/robot_jog.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "common/error.h"
#include "common/process/signal_wait.h"
#include "common/time.h"
#include "msgs/robot_bus_auth.h"
#include "msgs/robot_bus_endpoint.h"
#include "msgs/robot_bus_watch.h"

namespace ddpgfd::robot_tools {

int64_t JogJoint(bus::Bus& bus, const JogOptions& o) {
  if (o.joint < 0 || o.joint > 6) throw StartupError("--joint: use 0..6");
  if (!std::isfinite(o.velocity)) throw StartupError("--velocity: a finite number");
  if (!(o.rate_hz > 0 && o.rate_hz <= 100)) throw StartupError("--rate-hz: use (0, 100]");
  const msgs::Key actor_key = msgs::RoleKey(o.key_file, "actor");
  msgs::RobotBusWatch watch(bus, msgs::LoadWatchKeys(o.key_file));
  const auto gate = watch.WaitForStatus([](const ddpgfd_msgs::safety_status_t&) { return true; }, std::chrono::seconds(10));
  if (!gate) throw StartupError("robot-jog: no SAFETY_STATUS from a gate within 10 s");
  auto publisher = bus.MakePublisher(bus::kAgentCommand);
  msgs::SignedSender<ddpgfd_msgs::agent_command_t> sender(bus::kAgentCommand.name, actor_key, o.actor_id, NowUtime());
  std::printf("jogging joint %d at %.3f rad/s for gate session %lld\n", o.joint, o.velocity,
              static_cast<long long>(gate->session_id));
  std::fflush(stdout);
  const auto period_ms = static_cast<int64_t>(std::llround(1000.0 / o.rate_hz));
  const int64_t start = MonotonicNs();
  int64_t sent = 0;
  // Sleeps between commands double as the wait for SIGINT / SIGTERM.
  while (!TerminationSignalWithin(sent == 0 ? 0 : period_ms)) {
    const double t = static_cast<double>(MonotonicNs() - start) * 1e-9;
    if (o.seconds > 0 && t >= o.seconds) break;
    const bool reversed = o.flip_s > 0 && static_cast<int64_t>(t / o.flip_s) % 2 == 1;
    ddpgfd_msgs::agent_command_t c{};
    c.gate_session_id = gate->session_id;
    c.qd[o.joint] = reversed ? -o.velocity : o.velocity;
    sender.Stamp(c, NowUtime());
    publisher.PublishBestEffort(c);
    ++sent;
  }
  spdlog::info("robot-jog: {} commands sent", sent);
  return sent;
}

}  // namespace ddpgfd::robot_tools
