// robot_message_bytes DIR: writes one robot_state_t and one safety_status_t
// with known values, LCM-encoded, to DIR/robot_state.bin and
// DIR/safety_status.bin (for the lcm-spy types check in Java).
#include <fstream>
#include <string>
#include <vector>

#include "lcmtypes/ddpgfd_msgs/robot_state_t.hpp"
#include "lcmtypes/ddpgfd_msgs/safety_status_t.hpp"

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
  return 0;
}
