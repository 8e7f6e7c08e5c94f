#pragma once

#include <algorithm>
#include <string_view>
#include <vector>

#include "msgs/robot_bus_auth.h"

namespace ddpgfd::msgs {

// Signing and checking the robot bus's messages (agent_command_t,
// robot_command_t, robot_state_t: each has a byte mac[16]): the MAC covers
// the channel and the message as encoded with its mac zeroed (LCM encodes
// deterministically, so the receiver re-encodes what the sender signed).

template <typename T>
std::vector<uint8_t> EncodedWithoutMac(T message) {
  std::fill(std::begin(message.mac), std::end(message.mac), uint8_t{0});
  std::vector<uint8_t> bytes(static_cast<size_t>(message.getEncodedSize()));
  message.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  return bytes;
}

template <typename T>
void SignMessage(T& message, std::string_view channel, const Key& key) {
  const Mac mac = ComputeMac(key, channel, EncodedWithoutMac(message));
  std::copy(mac.begin(), mac.end(), std::begin(message.mac));
}

template <typename T>
bool MessageMacMatches(const T& message, std::string_view channel, const Key& key) {
  Mac mac{};
  std::copy(std::begin(message.mac), std::end(message.mac), mac.begin());
  return MacMatches(key, channel, EncodedWithoutMac(message), mac);
}

}  // namespace ddpgfd::msgs
