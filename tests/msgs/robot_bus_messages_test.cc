// Robot-bus messages signed by their sender and checked by their receiver,
// over the wire: any changed byte, another channel or another role's key is
// refused.
#include <gtest/gtest.h>

#include "lcmtypes/ddpgfd_msgs/agent_command_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_command_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_state_t.hpp"
#include "lcmtypes/ddpgfd_msgs/safety_control_t.hpp"
#include "lcmtypes/ddpgfd_msgs/scene_reset_t.hpp"
#include "lcmtypes/ddpgfd_msgs/scene_state_t.hpp"
#include "lcmtypes/ddpgfd_msgs/safety_status_t.hpp"
#include "msgs/robot_bus_endpoint.h"
#include "msgs/robot_bus_messages.h"

#include <cmath>
#include <limits>

namespace ddpgfd::msgs {
namespace {

// GCC 12 reports lcm-gen's decode (inlined here) as reading msg_hash
// uninitialised; it is read from the buffer first. A false positive.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
template <typename T>
std::vector<uint8_t> Encode(const T& m) {
  std::vector<uint8_t> bytes(static_cast<size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  return bytes;
}
template <typename T>
bool Decode(const std::vector<uint8_t>& bytes, T* m) {
  return m->decode(bytes.data(), 0, static_cast<int>(bytes.size())) == static_cast<int>(bytes.size());
}
#pragma GCC diagnostic pop

template <typename T>
class RobotBusMessages : public ::testing::Test {};
using Types = ::testing::Types<ddpgfd_msgs::agent_command_t, ddpgfd_msgs::robot_command_t, ddpgfd_msgs::robot_state_t,
                               ddpgfd_msgs::safety_status_t, ddpgfd_msgs::safety_control_t,
                               ddpgfd_msgs::scene_state_t, ddpgfd_msgs::scene_reset_t>;
TYPED_TEST_SUITE(RobotBusMessages, Types);

TYPED_TEST(RobotBusMessages, SignedOverTheWireAndTamperingRefused) {
  Key key{}, other{};
  key.fill(0x5a);
  other.fill(0x5b);
  TypeParam m{};
  m.utime = 1'700'000'000'000'000;
  m.seq = 42;
  m.source_id = 3;
  m.session_id = 77;
  SignMessage(m, "CHANNEL", key);
  const auto bytes = Encode(m);
  TypeParam received{};
  ASSERT_TRUE(Decode(bytes, &received));
  EXPECT_TRUE(MessageMacMatches(received, "CHANNEL", key));
  EXPECT_FALSE(MessageMacMatches(received, "OTHER_CHANNEL", key));
  EXPECT_FALSE(MessageMacMatches(received, "CHANNEL", other));
  // Every byte after the fingerprint: a changed value (or MAC) is refused.
  int refused = 0, decoded = 0;
  for (size_t i = 8; i < bytes.size(); ++i) {
    auto copy = bytes;
    copy[i] ^= 0x10;
    TypeParam tampered{};
    if (!Decode(copy, &tampered)) continue;
    ++decoded;
    refused += MessageMacMatches(tampered, "CHANNEL", key) ? 0 : 1;
  }
  EXPECT_GT(decoded, 0);
  EXPECT_EQ(refused, decoded);
}

}  // namespace
}  // namespace ddpgfd::msgs

namespace ddpgfd::msgs {
namespace {

TEST(SceneStateChecks, PoseMustBeFiniteWithAUnitQuaternion) {
  ddpgfd_msgs::scene_state_t m{};
  m.socket_pos[0] = 0.6;
  m.socket_quat[0] = std::cos(0.1);
  m.socket_quat[3] = std::sin(0.1);  // a yaw of 0.2 rad: unit length
  EXPECT_TRUE(FiniteValues(m));
  m.socket_quat[0] = 0.9;  // |q|^2 = 0.81 + 0.0099 -> off by 0.18
  EXPECT_FALSE(FiniteValues(m));
  m.socket_quat[0] = std::cos(0.1);
  m.socket_pos[2] = std::nan("");
  EXPECT_FALSE(FiniteValues(m));
  m.socket_pos[2] = 0;
  m.socket_quat[1] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(FiniteValues(m));
}

}  // namespace
}  // namespace ddpgfd::msgs
