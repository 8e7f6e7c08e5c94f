// Every message type, on every channel that carries it, round-trips through each
// transport (in-process, LCM multicast, Cyclone DDS) with equal contents.
// Runs in a private network namespace (tests/support/netns_run).
#include <gtest/gtest.h>

#include <tuple>

#include "common/bus/bus.h"
#include "lcmtypes/message_fill.h"
#include "lcmtypes/message_list.h"
#include "tests/support/bus_test_util.h"
#include "tests/support/payload_hash.h"

namespace ddpgfd::bus {
namespace {

using testing::Encode;
using testing::Inbox;

struct TransportCase {
  const char* name;
  BusConfig (*config)();
};

class BusRoundTripTest : public ::testing::TestWithParam<TransportCase> {};

template <typename T>
int RoundTripEveryChannelOf(Bus& bus, uint64_t seed) {
  int channels = 0;
  for (const auto& spec : bus.channels().specs()) {
    if (spec.type_name != lcmtypes::FullTypeName<T>()) continue;
    ++channels;
    const Channel<T> channel{spec.name.c_str()};
    Inbox<T> inbox;
    auto subscription = bus.Subscribe(channel, inbox.Handler());
    auto publisher = bus.MakePublisher(channel);
    EXPECT_TRUE(publisher.WaitForSubscribers(1, 10000)) << spec.name;
    std::vector<std::vector<uint8_t>> sent;
    for (uint64_t i = 0; i < 3; ++i) {
      T message;
      lcmtypes::RandomFiller filler(seed * 100 + i);
      lcmtypes::FillRandom(message, filler);
      EXPECT_TRUE(publisher.Publish(message).ok()) << spec.name;
      sent.push_back(Encode(message));
      // Keep-last-1 channels (robot loop, weights) keep only the newest: let
      // each one arrive before the next.
      EXPECT_EQ(inbox.WaitFor(i + 1, 5000), i + 1) << spec.name << " " << lcmtypes::FullTypeName<T>();
    }
    const auto received = inbox.Messages();
    EXPECT_EQ(received.size(), sent.size()) << spec.name;
    for (size_t i = 0; i < std::min(received.size(), sent.size()); ++i) {
      EXPECT_EQ(Encode(received[i]), sent[i]) << spec.name << " message " << i;
    }
    const ChannelStats stats = bus.Stats(spec.name);
    EXPECT_EQ(stats.published, 3) << spec.name;
    EXPECT_EQ(stats.delivered, 3) << spec.name;
    EXPECT_EQ(stats.decode_errors(), 0) << spec.name;
  }
  return channels;
}

// Every top-level type must travel on at least one channel of the table.
template <typename T>
void RoundTripType(Bus& bus, uint64_t seed) {
  EXPECT_GE(RoundTripEveryChannelOf<T>(bus, seed), 1) << "no channel carries " << lcmtypes::FullTypeName<T>();
}

template <typename... Ts>
void RoundTripAllTypes(Bus& bus, std::tuple<Ts...>* /*types*/) {
  uint64_t seed = 1;
  (RoundTripType<Ts>(bus, seed++), ...);
}

TEST_P(BusRoundTripTest, EveryTypeOnEveryChannel) {
  Bus bus(GetParam().config());  // (no liveness probe: it would add to BENCH_LCM's counts)
  RoundTripAllTypes(bus, static_cast<lcmtypes::AllMessageTypes*>(nullptr));
}

TEST_P(BusRoundTripTest, LargeWeightsMessageArrivesWhole) {
  Bus bus(GetParam().config());
  ASSERT_TRUE(testing::WaitUntilLive(bus));
  Inbox<ddpgfd_msgs::policy_weights_t> inbox;
  auto subscription = bus.Subscribe(kPolicyWeights, inbox.Handler());
  auto publisher = bus.MakePublisher(kPolicyWeights);
  ASSERT_TRUE(publisher.WaitForSubscribers(1, 10000));
  ddpgfd_msgs::policy_weights_t w{};
  w.version = 42;
  w.num_values = 80'000;  // 320 kB: many UDP fragments / DDS fragments
  w.values.resize(80'000);
  for (size_t i = 0; i < w.values.size(); ++i) w.values[i] = static_cast<float>(i) * 0.5f;
  ASSERT_TRUE(publisher.Publish(w).ok());
  ASSERT_EQ(inbox.WaitFor(1, 10000), 1u);
  EXPECT_EQ(Encode(inbox.Messages()[0]), Encode(w));
}

INSTANTIATE_TEST_SUITE_P(Transports, BusRoundTripTest,
                         ::testing::Values(TransportCase{"in_process", &testing::InProcessConfig},
                                           TransportCase{"lcm", &testing::AllOnLcmConfig},
                                           TransportCase{"dds", &testing::AllOnDdsConfig}),
                         [](const auto& test) { return std::string(test.param.name); });

}  // namespace
}  // namespace ddpgfd::bus
