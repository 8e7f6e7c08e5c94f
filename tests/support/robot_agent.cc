// robot_agent: a stand-in robot actor for the safety tests -- sends one
// constant joint velocity as actor-signed AGENT_COMMAND for the running
// gate's session at a fixed rate, until killed.
//   robot_agent KEY_FILE ACTOR_ID JOINT VELOCITY [RATE_HZ]
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "common/bus/bus.h"
#include "common/time.h"
#include "msgs/robot_bus_auth.h"
#include "msgs/robot_bus_endpoint.h"
#include "tools/robot/gate_watch.h"

int main(int argc, char** argv) {
  using namespace ddpgfd;
  if (argc < 5) {
    std::fprintf(stderr, "usage: robot_agent KEY_FILE ACTOR_ID JOINT VELOCITY [RATE_HZ]\n");
    return 2;
  }
  const std::string key_file = argv[1];
  const auto actor_id = static_cast<int32_t>(std::stoi(argv[2]));
  const auto joint = static_cast<size_t>(std::stoi(argv[3]));
  const double velocity = std::stod(argv[4]);
  const double rate = argc > 5 ? std::stod(argv[5]) : 6.0;
  bus::Bus bus{bus::BusConfig{}};
  robot_tools::GateWatch watch(bus, msgs::RoleKey(key_file, "safety"), msgs::RoleKey(key_file, "driver"));
  const auto status = watch.WaitForStatus([](const auto&) { return true; }, std::chrono::seconds(10));
  if (!status) {
    std::fprintf(stderr, "robot_agent: no gate\n");
    return 1;
  }
  auto publisher = bus.MakePublisher(bus::kAgentCommand);
  msgs::SignedSender<ddpgfd_msgs::agent_command_t> sender(bus::kAgentCommand.name, msgs::RoleKey(key_file, "actor"),
                                                          actor_id, NowUtime());
  std::printf("commanding\n");
  std::fflush(stdout);
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / rate));
  for (auto next = std::chrono::steady_clock::now();; next += period) {
    std::this_thread::sleep_until(next);
    ddpgfd_msgs::agent_command_t c{};
    c.gate_session_id = status->session_id;
    if (joint < 7) c.qd[joint] = velocity;
    sender.Stamp(c, NowUtime());
    publisher.PublishBestEffort(c);
  }
}
