// robot_message_bytes DIR: writes one message of each robot-bus type with
// known values, LCM-encoded, to DIR/<type>.bin (robot_state, robot_command,
// agent_command, safety_status, scene_state, scene_reset) for the lcm-spy
// types check in Java.
#include <fstream>
#include <string>
#include <vector>

#include "lcmtypes/ddpgfd_msgs/agent_command_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_command_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_state_t.hpp"
#include "lcmtypes/ddpgfd_msgs/safety_status_t.hpp"
#include "lcmtypes/ddpgfd_msgs/scene_reset_t.hpp"
#include "lcmtypes/ddpgfd_msgs/scene_state_t.hpp"

template <typename T>
void Write(const T& m, const std::string& path) {
  std::vector<char> bytes(static_cast<size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string dir = argv[1];
  ddpgfd_msgs::robot_state_t s{};
  s.utime = 1'765'000'000'123'456;
  s.seq = 42;
  s.mode = ddpgfd_msgs::robot_state_t::MODE_HOLD;
  s.q[6] = 3.3161;
  s.f_ext[2] = -40.5;
  Write(s, dir + "/robot_state.bin");
  ddpgfd_msgs::safety_status_t t{};
  t.utime = 1'765'000'000'654'321;
  t.state = ddpgfd_msgs::safety_status_t::STATE_FAULT;
  t.fault_code = 2;
  t.ticks = 123'456;
  t.wakeup_p99_us = 226.5f;
  t.velocity_limited[3] = true;
  Write(t, dir + "/safety_status.bin");
  ddpgfd_msgs::robot_command_t c{};
  c.utime = 1'765'000'000'000'007;
  c.state_seq = 41;
  c.mode = ddpgfd_msgs::robot_state_t::MODE_VELOCITY;
  c.qd[1] = -0.25;
  Write(c, dir + "/robot_command.bin");
  ddpgfd_msgs::agent_command_t a{};
  a.utime = 1'765'000'000'000'008;
  a.source_id = 3;
  a.policy_version = 77;
  a.qd[6] = 0.125;
  Write(a, dir + "/agent_command.bin");
  ddpgfd_msgs::scene_state_t e{};
  e.utime = 1'765'000'000'000'009;
  e.source = ddpgfd_msgs::scene_state_t::SOURCE_CALIBRATION;
  e.reset_id = 5;
  e.socket_pos[0] = 0.675;
  e.socket_quat[0] = 1.0;
  Write(e, dir + "/scene_state.bin");
  ddpgfd_msgs::scene_reset_t r{};
  r.utime = 1'765'000'000'000'010;
  r.reset_id = 6;
  r.seed = 123;
  Write(r, dir + "/scene_reset.bin");
  return 0;
}
