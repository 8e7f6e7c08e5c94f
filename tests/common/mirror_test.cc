// The mirror republishes DDS channels onto LCM, byte for byte, at a bounded
// rate, and always lets the newest message through. Runs in a network namespace.
#include "common/bus/mirror.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <thread>

#include "common/error.h"
#include "tests/support/bus_test_util.h"
#include "tests/support/payload_hash.h"

namespace ddpgfd::bus {
namespace {

using testing::Encode;
using testing::Inbox;

ddpgfd_msgs::policy_weights_t Weights(int64_t version) {
  ddpgfd_msgs::policy_weights_t w{};
  w.version = version;
  w.num_values = 1000;
  w.values.assign(1000, static_cast<float>(version));
  return w;
}

TEST(Mirror, RepublishesDdsOnLcmAtABoundedRateAndKeepsTheNewest) {
  Bus bus{BusConfig{}};  // the table: POLICY_WEIGHTS on DDS
  Bus lcm_view(testing::AllOnLcmConfig());  // what lcm-spy sees
  ASSERT_TRUE(testing::WaitUntilLive(lcm_view));
  Inbox<ddpgfd_msgs::policy_weights_t> on_lcm;
  auto lcm_subscription = lcm_view.Subscribe(kPolicyWeights, on_lcm.Handler());

  MirrorConfig config;
  config.channels = {"POLICY_WEIGHTS"};
  config.max_rate_hz = 10.0;
  Mirror mirror(bus, config);
  auto publisher = bus.MakePublisher(kPolicyWeights);
  ASSERT_TRUE(publisher.WaitForSubscribers(1, 10000));

  // 100 versions over ~1 s: at 10 Hz at most ~11 may pass.
  const int64_t start = MonotonicNs();
  for (int64_t v = 1; v <= 100; ++v) {
    ASSERT_TRUE(publisher.Publish(Weights(v)).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const double elapsed_s = static_cast<double>(MonotonicNs() - start) * 1e-9;
  ASSERT_TRUE(testing::Eventually([&] {
    const auto m = on_lcm.Messages();
    return !m.empty() && m.back().version == 100;
  }, 3000)) << "the newest version must reach LCM";
  const auto received = on_lcm.Messages();
  EXPECT_LE(static_cast<double>(received.size()), elapsed_s * config.max_rate_hz + 2.0);
  EXPECT_GE(received.size(), 3u);
  for (size_t i = 1; i < received.size(); ++i) EXPECT_GT(received[i].version, received[i - 1].version);
  EXPECT_EQ(Encode(received.back()), Encode(Weights(100)));

  const MirrorStats stats = mirror.Stats("POLICY_WEIGHTS");
  EXPECT_EQ(stats.received, 100);
  EXPECT_EQ(stats.forwarded, static_cast<int64_t>(received.size()));
  EXPECT_EQ(stats.received, stats.forwarded + stats.skipped);
  EXPECT_EQ(stats.errors, 0);
}

TEST(Mirror, MessagesOverTheSizeLimitAreNotRepublishedButCounted) {
  Bus bus{BusConfig{}};
  Bus lcm_view(testing::AllOnLcmConfig());
  ASSERT_TRUE(testing::WaitUntilLive(lcm_view));
  Inbox<ddpgfd_msgs::policy_weights_t> on_lcm;
  auto lcm_subscription = lcm_view.Subscribe(kPolicyWeights, on_lcm.Handler());
  MirrorConfig config;
  config.channels = {"POLICY_WEIGHTS"};
  config.max_message_bytes = 2000;  // 1000 floats are 4000 bytes and more; 10 are under 100
  Mirror mirror(bus, config);
  auto publisher = bus.MakePublisher(kPolicyWeights);
  ASSERT_TRUE(publisher.WaitForSubscribers(1, 10000));
  ASSERT_TRUE(publisher.Publish(Weights(1)).ok());  // too large
  ddpgfd_msgs::policy_weights_t small{};
  small.version = 2;
  small.num_values = 10;
  small.values.assign(10, 2.0f);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));  // past the rate limit's interval
  ASSERT_TRUE(publisher.Publish(small).ok());
  ASSERT_TRUE(testing::Eventually([&] { return !on_lcm.Messages().empty(); }, 3000));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const auto received = on_lcm.Messages();
  ASSERT_EQ(received.size(), 1u);
  EXPECT_EQ(received.front().version, 2);
  const MirrorStats stats = mirror.Stats("POLICY_WEIGHTS");
  EXPECT_EQ(stats.received, 2);
  EXPECT_EQ(stats.too_large, 1);
  EXPECT_EQ(stats.forwarded, 1);
}

TEST(Mirror, DefaultsToEveryTrainingTopicAndRejectsLcmOnes) {
  Bus bus{BusConfig{}};
  Mirror all(bus, MirrorConfig{});
  // The six training topics the mirror role may read under DDS Security; not
  // the benchmarks' BENCH_DDS (a subscription the grant would refuse).
  std::vector<std::string> got = all.channels();
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, (std::vector<std::string>{"POLICY_WEIGHTS", "PRIORITY_UPDATE", "SAMPLE_REQUEST", "SAMPLE_RESPONSE",
                                           "TRANSITIONS", "TRANSITION_ACK"}));
  MirrorConfig bad;
  bad.channels = {"ROBOT_STATE"};
  EXPECT_THROW(Mirror(bus, bad), StartupError);
}

}  // namespace
}  // namespace ddpgfd::bus
