// Bad payloads on a channel are dropped and counted by kind; the subscriber
// keeps delivering the good messages around them. Runs in a network namespace.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <random>

#include "common/bus/bus.h"
#include "tests/support/bus_test_util.h"
#include "tests/support/payload_hash.h"

namespace ddpgfd::bus {
namespace {

using testing::Encode;
using testing::Inbox;

ddpgfd_msgs::episode_report_t Report(int64_t seq) {
  ddpgfd_msgs::episode_report_t r{};
  r.seq = seq;
  r.task = "peg";
  r.reward = "sparse";
  r.steps = 25;
  r.success = 1;
  return r;
}

struct BusCase {
  const char* name;
  BusConfig (*config)();
};

class DecodeErrorsTest : public ::testing::TestWithParam<BusCase> {};

TEST_P(DecodeErrorsTest, BadPayloadsAreCountedAndGoodOnesStillArrive) {
  Bus bus(GetParam().config());
  ASSERT_TRUE(testing::WaitUntilLive(bus));
  const ChannelSpec& spec = bus.channels().Get(kEpisodeReport.name);
  Inbox<ddpgfd_msgs::episode_report_t> inbox;
  auto subscription = bus.Subscribe(kEpisodeReport, inbox.Handler());
  auto raw = bus.CreateRawWriter(spec);
  ASSERT_TRUE(raw->WaitForReaders(1, 10000));
  auto publisher = bus.MakePublisher(kEpisodeReport);

  auto send_raw = [&](const std::vector<uint8_t>& bytes) { ASSERT_TRUE(raw->Write(bytes).ok()); };
  // Pace sends so best-effort LCM queues never overflow: the counts are exact.
  auto settle = [&](int64_t received) {
    ASSERT_TRUE(testing::Eventually([&] { return bus.Stats(spec.name).received >= received; }, 5000));
  };

  ASSERT_TRUE(publisher.Publish(Report(0)).ok());
  settle(1);
  std::mt19937_64 rng(5);
  std::vector<uint8_t> garbage(300);
  for (auto& b : garbage) b = static_cast<uint8_t>(rng());
  send_raw(garbage);  // random bytes: not our fingerprint
  settle(2);
  ddpgfd_msgs::actor_stats_t other{};
  send_raw(Encode(other));  // a well-formed message of another type
  settle(3);
  auto good = Encode(Report(1));
  send_raw({good.begin(), good.begin() + 20});  // truncated
  settle(4);
  auto hostile = good;
  // task's length field (after fingerprint, utime, seq, actor_id, episode_id, is_eval)
  const size_t task_length = 37;
  hostile[task_length] = 0x7f;
  hostile[task_length + 1] = hostile[task_length + 2] = hostile[task_length + 3] = 0xff;
  send_raw(hostile);  // length field far beyond the datagram
  settle(5);
  send_raw({good.begin(), good.begin() + 7});  // shorter than a fingerprint
  settle(6);
  ASSERT_TRUE(publisher.Publish(Report(2)).ok());
  settle(7);

  ASSERT_EQ(inbox.WaitFor(2, 5000), 2u);
  const auto received = inbox.Messages();
  EXPECT_EQ(received[0].seq, 0);
  EXPECT_EQ(received[1].seq, 2);
  EXPECT_EQ(received[1].task, "peg");
  const ChannelStats stats = bus.Stats(spec.name);
  EXPECT_EQ(stats.received, 7);
  EXPECT_EQ(stats.delivered, 2);
  EXPECT_EQ(stats.wrong_fingerprint, 2);
  EXPECT_EQ(stats.malformed, 2);
  EXPECT_EQ(stats.too_short, 1);
  EXPECT_EQ(stats.decode_errors(), 5);
  // Other channels are untouched.
  EXPECT_EQ(bus.Stats(kActorStats.name).received, 0);
}

TEST_P(DecodeErrorsTest, OversizedMessagesAreDroppedOnBothSides) {
  BusConfig config = GetParam().config();
  config.channels.ApplyOverride("EPISODE_REPORT.max_message_bytes", ConfigValue(int64_t{200}));
  Bus bus(config);
  ASSERT_TRUE(testing::WaitUntilLive(bus));
  Inbox<ddpgfd_msgs::episode_report_t> inbox;
  auto subscription = bus.Subscribe(kEpisodeReport, inbox.Handler());
  auto publisher = bus.MakePublisher(kEpisodeReport);
  ASSERT_TRUE(publisher.WaitForSubscribers(1, 10000));
  ASSERT_TRUE(publisher.Publish(Report(0)).ok());
  ASSERT_EQ(inbox.WaitFor(1, 5000), 1u);
  auto big = Report(1);
  big.task.assign(300, 'x');
  EXPECT_EQ(publisher.Publish(big).code(), Status::Code::kTooLarge);
  // A writer that ignores the limit still cannot get it past the receiver.
  auto raw = bus.CreateRawWriter(bus.channels().Get(kEpisodeReport.name));
  ASSERT_TRUE(raw->Write(Encode(big)).ok());
  ASSERT_TRUE(testing::Eventually([&] { return bus.Stats(kEpisodeReport.name).oversized == 1; }, 5000))
      << "received " << bus.Stats(kEpisodeReport.name).received << ", delivered "
      << bus.Stats(kEpisodeReport.name).delivered;
  ASSERT_TRUE(publisher.Publish(Report(2)).ok());
  ASSERT_EQ(inbox.WaitFor(2, 5000), 2u);
  const ChannelStats stats = bus.Stats(kEpisodeReport.name);
  EXPECT_EQ(stats.publish_errors, 1);
  EXPECT_EQ(stats.published, 2);
  EXPECT_EQ(stats.received, 3);
  EXPECT_EQ(stats.delivered, 2);
}

TEST_P(DecodeErrorsTest, ThrowingHandlerIsCountedAndDeliveryGoesOn) {
  Bus bus(GetParam().config());
  ASSERT_TRUE(testing::WaitUntilLive(bus));
  int calls = 0;
  auto subscription = bus.Subscribe(kEpisodeReport, std::function<void(const ddpgfd_msgs::episode_report_t&)>(
                                                         [&](const ddpgfd_msgs::episode_report_t& r) {
                                                           ++calls;
                                                           if (r.seq == 0) throw std::runtime_error("bad");
                                                         }));
  auto publisher = bus.MakePublisher(kEpisodeReport);
  ASSERT_TRUE(publisher.WaitForSubscribers(1, 10000));
  ASSERT_TRUE(publisher.Publish(Report(0)).ok());
  ASSERT_TRUE(testing::Eventually([&] { return bus.Stats(kEpisodeReport.name).handler_errors == 1; }, 5000));
  ASSERT_TRUE(publisher.Publish(Report(1)).ok());
  ASSERT_TRUE(testing::Eventually([&] { return bus.Stats(kEpisodeReport.name).delivered == 2; }, 5000));
  EXPECT_EQ(bus.Stats(kEpisodeReport.name).handler_errors, 1);
}

INSTANTIATE_TEST_SUITE_P(Transports, DecodeErrorsTest,
                         ::testing::Values(BusCase{"in_process", &testing::InProcessConfig},
                                           BusCase{"lcm", [] { return BusConfig{}; }},
                                           BusCase{"dds", &testing::AllOnDdsConfig}),
                         [](const auto& test) { return std::string(test.param.name); });

// A UDP datagram that is not LCM at all, sent to the training group's port:
// LCM discards it below us, and the subscriber keeps working.
TEST(LcmForeignDatagram, IsIgnoredAndDeliveryGoesOn) {
  Bus bus{BusConfig{}};
  Inbox<ddpgfd_msgs::episode_report_t> inbox;
  auto subscription = bus.Subscribe(kEpisodeReport, inbox.Handler());
  auto publisher = bus.MakePublisher(kEpisodeReport);
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  const unsigned char ttl = 0;
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof(ttl));
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(7668);  // BusConfig default training URL
  inet_pton(AF_INET, "239.255.76.68", &to.sin_addr);
  std::vector<uint8_t> junk(512, 0x5a);
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(sendto(fd, junk.data(), junk.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to)),
              static_cast<ssize_t>(junk.size()));
  }
  close(fd);
  ASSERT_TRUE(publisher.Publish(Report(9)).ok());
  ASSERT_EQ(inbox.WaitFor(1, 5000), 1u);
  EXPECT_EQ(inbox.Messages()[0].seq, 9);
}

}  // namespace
}  // namespace ddpgfd::bus
