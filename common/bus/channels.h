#pragma once

// The one table of channels (DESIGN.md): name, LCM type, bus and QoS of every
// stream. Components name channels through the typed constants below; a
// deployment may override bus and QoS per channel in config ([channels.NAME]).

#include <string>
#include <string_view>
#include <vector>

#include "common/bus/channel_spec.h"
#include "common/config/config_registry.h"
#include "lcmtypes/ddpgfd_msgs/actor_stats_t.hpp"
#include "lcmtypes/ddpgfd_msgs/agent_command_t.hpp"
#include "lcmtypes/ddpgfd_msgs/bench_payload_t.hpp"
#include "lcmtypes/ddpgfd_msgs/episode_report_t.hpp"
#include "lcmtypes/ddpgfd_msgs/learner_stats_t.hpp"
#include "lcmtypes/ddpgfd_msgs/policy_weights_t.hpp"
#include "lcmtypes/ddpgfd_msgs/priority_update_t.hpp"
#include "lcmtypes/ddpgfd_msgs/replay_stats_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_command_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_state_t.hpp"
#include "lcmtypes/ddpgfd_msgs/safety_control_t.hpp"
#include "lcmtypes/ddpgfd_msgs/safety_status_t.hpp"
#include "lcmtypes/ddpgfd_msgs/scene_reset_t.hpp"
#include "lcmtypes/ddpgfd_msgs/scene_state_t.hpp"
#include "lcmtypes/ddpgfd_msgs/sample_request_t.hpp"
#include "lcmtypes/ddpgfd_msgs/sample_response_t.hpp"
#include "lcmtypes/ddpgfd_msgs/transition_ack_t.hpp"
#include "lcmtypes/ddpgfd_msgs/transition_batch_t.hpp"

namespace ddpgfd::bus {


// Training data (DDS).
inline constexpr Channel<ddpgfd_msgs::transition_batch_t> kTransitions{"TRANSITIONS"};
inline constexpr Channel<ddpgfd_msgs::transition_ack_t> kTransitionAck{"TRANSITION_ACK"};
inline constexpr Channel<ddpgfd_msgs::sample_request_t> kSampleRequest{"SAMPLE_REQUEST"};
inline constexpr Channel<ddpgfd_msgs::sample_response_t> kSampleResponse{"SAMPLE_RESPONSE"};
inline constexpr Channel<ddpgfd_msgs::priority_update_t> kPriorityUpdate{"PRIORITY_UPDATE"};
inline constexpr Channel<ddpgfd_msgs::policy_weights_t> kPolicyWeights{"POLICY_WEIGHTS"};
// Telemetry (LCM training URL).
inline constexpr Channel<ddpgfd_msgs::episode_report_t> kEpisodeReport{"EPISODE_REPORT"};
inline constexpr Channel<ddpgfd_msgs::learner_stats_t> kLearnerStats{"LEARNER_STATS"};
inline constexpr Channel<ddpgfd_msgs::replay_stats_t> kReplayStats{"REPLAY_STATS"};
inline constexpr Channel<ddpgfd_msgs::actor_stats_t> kActorStats{"ACTOR_STATS"};
// Robot loop (LCM robot URL).
inline constexpr Channel<ddpgfd_msgs::robot_state_t> kRobotState{"ROBOT_STATE"};
inline constexpr Channel<ddpgfd_msgs::robot_command_t> kRobotCommand{"ROBOT_COMMAND"};
inline constexpr Channel<ddpgfd_msgs::agent_command_t> kAgentCommand{"AGENT_COMMAND"};
inline constexpr Channel<ddpgfd_msgs::safety_status_t> kSafetyStatus{"SAFETY_STATUS"};
inline constexpr Channel<ddpgfd_msgs::safety_control_t> kSafetyControl{"SAFETY_CONTROL"};
// The task scene beside the arm (robot LCM URL): where the socket is, and requests to re-place it.
inline constexpr Channel<ddpgfd_msgs::scene_state_t> kSceneState{"SCENE_STATE"};
inline constexpr Channel<ddpgfd_msgs::scene_reset_t> kSceneReset{"SCENE_RESET"};
// The bus benchmark, one channel per bus.
inline constexpr Channel<ddpgfd_msgs::bench_payload_t> kBenchLcm{"BENCH_LCM"};
inline constexpr Channel<ddpgfd_msgs::bench_payload_t> kBenchDds{"BENCH_DDS"};

class ChannelTable {
 public:
  // The defaults of DESIGN.md.
  static ChannelTable Default();

  const std::vector<ChannelSpec>& specs() const { return specs_; }
  const ChannelSpec* Find(std::string_view name) const;
  // Throws StartupError when `name` is not in the table.
  const ChannelSpec& Get(std::string_view name) const;

  // One config override: subkey "NAME.field" with field one of bus, reliability,
  // durability, history, depth, max_blocking_ms, max_message_bytes. Throws
  // StartupError naming "channels.NAME.field" on an unknown channel, field or value.
  void ApplyOverride(const std::string& subkey, const ConfigValue& value);
  // Forces every channel onto one bus (tests, benchmarks); onto LCM, QoS
  // becomes best-effort, volatile, keep-last (queue depth kept).
  void MoveAllTo(BusKind bus);

  // Names, sizes and QoS combinations that the transports can honour.
  void Validate() const;

 private:
  std::vector<ChannelSpec> specs_;
};

}  // namespace ddpgfd::bus
