// The channel table holds DESIGN.md's defaults and validates overrides.
#include <gtest/gtest.h>

#include <set>

#include "common/bus/channels.h"
#include "common/error.h"

namespace ddpgfd::bus {
namespace {

TEST(ChannelTable, DefaultsFollowTheDesign) {
  const ChannelTable table = ChannelTable::Default();
  EXPECT_NO_THROW(table.Validate());
  std::set<std::string> names;
  for (const auto& spec : table.specs()) EXPECT_TRUE(names.insert(spec.name).second) << "duplicate " << spec.name;

  for (const char* name : {"TRANSITIONS", "TRANSITION_ACK", "SAMPLE_REQUEST", "SAMPLE_RESPONSE", "PRIORITY_UPDATE"}) {
    const ChannelSpec& s = table.Get(name);
    EXPECT_EQ(s.bus, BusKind::kDds) << name;
    EXPECT_EQ(s.qos.reliability, Reliability::kReliable) << name;
    EXPECT_EQ(s.qos.history, History::kKeepAll) << name;
  }
  const ChannelSpec& weights = table.Get("POLICY_WEIGHTS");
  EXPECT_EQ(weights.bus, BusKind::kDds);
  EXPECT_EQ(weights.qos.durability, Durability::kTransientLocal);
  EXPECT_EQ(weights.qos.history, History::kKeepLast);
  EXPECT_EQ(weights.qos.depth, 1);
  for (const char* name : {"ROBOT_STATE", "ROBOT_COMMAND", "AGENT_COMMAND", "SAFETY_STATUS", "SAFETY_CONTROL"}) {
    EXPECT_EQ(table.Get(name).bus, BusKind::kLcmRobot) << name;
  }
  for (const char* name : {"EPISODE_REPORT", "LEARNER_STATS", "REPLAY_STATS", "ACTOR_STATS"}) {
    EXPECT_EQ(table.Get(name).bus, BusKind::kLcmTraining) << name;
  }
  EXPECT_EQ(table.Get("ROBOT_STATE").type_name, "ddpgfd_msgs.robot_state_t");
  EXPECT_EQ(table.Get("ROBOT_STATE").fingerprint, ddpgfd_msgs::robot_state_t::getHash());
}

TEST(ChannelTable, OverridesApplyAndBadOnesNameTheKey) {
  ChannelTable table = ChannelTable::Default();
  table.ApplyOverride("EPISODE_REPORT.bus", ConfigValue(std::string("dds")));
  table.ApplyOverride("EPISODE_REPORT.reliability", ConfigValue(std::string("reliable")));
  EXPECT_EQ(table.Get("EPISODE_REPORT").bus, BusKind::kDds);
  EXPECT_EQ(table.Get("EPISODE_REPORT").qos.reliability, Reliability::kReliable);
  EXPECT_NO_THROW(table.Validate());
  try {
    table.ApplyOverride("TRANSITIONS.bus", ConfigValue(std::string("smoke_signals")));
    FAIL();
  } catch (const StartupError& e) {
    EXPECT_NE(std::string(e.what()).find("channels.TRANSITIONS.bus: unknown value 'smoke_signals'"), std::string::npos);
  }
  table.ApplyOverride("TRANSITIONS.bus", ConfigValue(std::string("lcm_training")));
  EXPECT_THROW(table.Validate(), StartupError);  // reliable on LCM
  EXPECT_THROW(table.Get("NO_SUCH_CHANNEL"), StartupError);
}

TEST(ChannelTable, MoveAllToLcmMakesEveryChannelBestEffort) {
  ChannelTable table = ChannelTable::Default();
  table.MoveAllTo(BusKind::kLcmTraining);
  EXPECT_NO_THROW(table.Validate());
  for (const auto& spec : table.specs()) {
    EXPECT_EQ(spec.bus, BusKind::kLcmTraining);
    EXPECT_EQ(spec.qos.reliability, Reliability::kBestEffort);
  }
}

}  // namespace
}  // namespace ddpgfd::bus
