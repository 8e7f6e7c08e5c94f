// LCM across two processes in a network namespace: 10,000 small messages, all
// received, seq contiguous.
#include <gtest/gtest.h>

#include <mutex>

#include "common/bus/bus.h"
#include "tests/support/bus_test_util.h"
#include "common/process/child_process.h"
#include "tests/support/helper_path.h"

namespace ddpgfd::bus {
namespace {

TEST(LcmTwoProcesses, TenThousandSmallMessagesAllArriveInOrder) {
  constexpr int64_t kCount = 10'000;
  Bus bus{BusConfig{}};
  std::mutex mutex;
  std::vector<int64_t> seqs;
  auto subscription = bus.Subscribe(kBenchLcm, std::function<void(const ddpgfd_msgs::bench_payload_t&)>(
                                                   [&](const ddpgfd_msgs::bench_payload_t& m) {
                                                     std::lock_guard lock(mutex);
                                                     seqs.push_back(m.seq);
                                                   }));
  ChildProcess sender({testing::HelperPath("bus_peer"), "lcm-send", "--count", std::to_string(kCount),
                                "--every", "100", "--pause-us", "1000"});
  ASSERT_TRUE(sender.WaitForLine("done", 60000));
  ASSERT_EQ(sender.Wait(10000), 0);
  ASSERT_TRUE(testing::Eventually([&] { return bus.Stats(kBenchLcm.name).received >= kCount; }, 5000))
      << "received " << bus.Stats(kBenchLcm.name).received;
  std::lock_guard lock(mutex);
  ASSERT_EQ(static_cast<int64_t>(seqs.size()), kCount);
  for (int64_t i = 0; i < kCount; ++i) ASSERT_EQ(seqs[static_cast<size_t>(i)], i) << "gap or reorder at " << i;
  EXPECT_EQ(bus.Stats(kBenchLcm.name).decode_errors(), 0);
}

}  // namespace
}  // namespace ddpgfd::bus
