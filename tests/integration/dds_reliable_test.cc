// DDS reliable across processes: 2 writers x 50,000 transition batches to a
// deliberately slow reader: 0 lost, 0 duplicated — backpressure, not loss.
#include <gtest/gtest.h>

#include <map>
#include <mutex>
#include <thread>

#include "common/bus/bus.h"
#include "tests/support/bus_test_util.h"
#include "common/process/child_process.h"
#include "tests/support/helper_path.h"

namespace ddpgfd::bus {
namespace {

TEST(DdsReliable, TwoWritersToASlowReaderLoseNothing) {
  constexpr int64_t kPerWriter = 50'000;
  Bus bus{BusConfig{}};
  std::mutex mutex;
  std::map<int32_t, std::vector<int64_t>> seqs_by_writer;
  int64_t handled = 0;
  auto subscription = bus.Subscribe(
      kTransitions, std::function<void(const ddpgfd_msgs::transition_batch_t&)>(
                        [&](const ddpgfd_msgs::transition_batch_t& b) {
                          {
                            std::lock_guard lock(mutex);
                            seqs_by_writer[b.actor_id].push_back(b.seq);
                            ++handled;
                          }
                          // Slow: a busy-wait of ~20 us per message, far below the writers' rate.
                          const int64_t until = MonotonicNs() + 20'000;
                          while (MonotonicNs() < until) {
                          }
                        }));
  std::vector<std::unique_ptr<ChildProcess>> writers;
  for (int id = 1; id <= 2; ++id) {
    writers.push_back(std::make_unique<ChildProcess>(std::vector<std::string>{
        testing::HelperPath("bus_peer"), "dds-write", "--writer-id", std::to_string(id), "--count",
        std::to_string(kPerWriter)}));
  }
  for (int id = 1; id <= 2; ++id) {
    auto& w = writers[static_cast<size_t>(id - 1)];
    const auto done = w->WaitForLine("done", 240000);
    ASSERT_TRUE(done) << "writer " << id << " did not finish";
    int64_t handled_of_writer = 0;
    {
      std::lock_guard lock(mutex);
      handled_of_writer = static_cast<int64_t>(seqs_by_writer[id].size());
    }
    std::cout << "writer " << id << ": " << *done << "; the reader had handled " << handled_of_writer
              << " of its messages\n";
    // Backpressure, not buffering: the queues are bounded (depth 256 on both
    // sides, ~1,000 in flight measured), so a writer finishes only when the slow
    // reader has nearly caught up. Unbounded buffering would leave most unhandled.
    EXPECT_GE(handled_of_writer, kPerWriter - kPerWriter / 10);
    ASSERT_EQ(w->Wait(30000), 0);
  }
  ASSERT_TRUE(testing::Eventually(
      [&] {
        std::lock_guard lock(mutex);
        return handled >= 2 * kPerWriter;
      },
      60000));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // nothing extra may follow
  std::lock_guard lock(mutex);
  ASSERT_EQ(seqs_by_writer.size(), 2u);
  for (const auto& [writer, seqs] : seqs_by_writer) {
    ASSERT_EQ(static_cast<int64_t>(seqs.size()), kPerWriter) << "writer " << writer;
    for (int64_t i = 0; i < kPerWriter; ++i) {
      ASSERT_EQ(seqs[static_cast<size_t>(i)], i) << "writer " << writer << ": loss, duplicate or reorder";
    }
  }
  EXPECT_EQ(bus.Stats(kTransitions.name).decode_errors(), 0);
  EXPECT_EQ(bus.Stats(kTransitions.name).delivered, 2 * kPerWriter);
}

}  // namespace
}  // namespace ddpgfd::bus
