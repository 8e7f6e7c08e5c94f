// DDS transient-local: a reader started 2 s after the last write of a >= 300 kB
// weights message still gets it, whole.
#include <gtest/gtest.h>

#include <thread>

#include "common/bus/bus.h"
#include "tests/support/bus_test_util.h"
#include "common/process/child_process.h"
#include "tests/support/helper_path.h"
#include "tests/support/payload_hash.h"

namespace ddpgfd::bus {
namespace {

TEST(DdsTransientLocal, LateReaderGetsTheLastWeights) {
  constexpr int32_t kValues = 80'000;  // 320 kB of floats
  ChildProcess writer({testing::HelperPath("bus_peer"), "dds-weights", "--values",
                                std::to_string(kValues), "--version", "17"});
  const auto written = writer.WaitForLine("written", 30000);
  ASSERT_TRUE(written);
  const auto hash = std::stoull(written->substr(8, written->find(' ', 8) - 8));
  const auto bytes = std::stoll(written->substr(written->rfind(' ') + 1));
  EXPECT_GE(bytes, 300'000);

  std::this_thread::sleep_for(std::chrono::seconds(2));
  Bus bus{BusConfig{}};  // the reader's participant did not exist at the write
  testing::Inbox<ddpgfd_msgs::policy_weights_t> inbox;
  auto subscription = bus.Subscribe(kPolicyWeights, inbox.Handler());
  ASSERT_EQ(inbox.WaitFor(1, 10000), 1u);
  const auto w = inbox.Messages()[0];
  EXPECT_EQ(w.version, 17);
  EXPECT_EQ(w.num_values, kValues);
  EXPECT_EQ(testing::EncodedHash(w), hash);
  writer.Signal(SIGTERM);
  EXPECT_EQ(writer.Wait(10000), 0);
}

}  // namespace
}  // namespace ddpgfd::bus
