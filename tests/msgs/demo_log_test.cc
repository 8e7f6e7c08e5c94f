// Demonstration logs: recorded episodes round-trip through the LCM log
// exactly; truncated, corrupt, foreign and mismatched logs are refused with a
// message that says what is wrong; a recorded joint trajectory goes through
// the same P-controller as the scripted demonstrator's.
#include "msgs/demo_log.h"
#include "tools/demos/demo_recorder.h"

#include <gtest/gtest.h>
#include <lcm/eventlog.h>

#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "lcmtypes/ddpgfd_msgs/actor_stats_t.hpp"
#include "sim/insertion_demonstrator.h"
#include "sim/insertion_env.h"

namespace ddpgfd::msgs {
using core::DemoSet;
using demos::EpisodeFromTrajectory;
using demos::RecordDemos;
namespace {

namespace fs = std::filesystem;

class DemoLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ddpgfd_demo_log_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  static std::vector<uint8_t> Bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
  }
  static void Write(const std::string& path, const std::vector<uint8_t>& bytes) {
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  // ReadDemoLog must refuse `path` with a message containing `what`.
  static void ExpectRefused(const std::string& path, const std::string& what, const std::string& task = "") {
    try {
      ReadDemoLog(path, task);
      ADD_FAILURE() << "accepted " << path;
    } catch (const StartupError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
  fs::path dir_;
};

TEST_F(DemoLogTest, RecordedDemonstrationsRoundTripExactly) {
  const DemoSet recorded = RecordDemos("peg", 5, 3);
  ASSERT_EQ(recorded.episodes.size(), 5u);
  EXPECT_GE(recorded.attempts, 5);
  const std::string path = Path("peg.lcmlog");
  WriteDemoLog(path, recorded, 10, 0.97f);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const DemoSet read = ReadDemoLog(path, "peg");
  EXPECT_EQ(read.task, "peg");
  ASSERT_EQ(read.episodes.size(), recorded.episodes.size());
  for (size_t e = 0; e < read.episodes.size(); ++e) {
    const auto& a = recorded.episodes[e];
    const auto& b = read.episodes[e];
    EXPECT_TRUE(b.terminated);  // every kept demonstration reached the goal
    EXPECT_EQ(b.final_obs, a.final_obs);
    ASSERT_EQ(b.steps.size(), a.steps.size());
    for (size_t t = 0; t < a.steps.size(); ++t) {
      EXPECT_EQ(b.steps[t].s, a.steps[t].s);
      EXPECT_EQ(b.steps[t].a, a.steps[t].a);
      EXPECT_EQ(b.steps[t].r, a.steps[t].r);
      EXPECT_EQ(b.steps[t].shaped, a.steps[t].shaped);
    }
    EXPECT_EQ(b.steps.back().r, 10.0f);  // the sparse reward at the goal
  }
}

TEST_F(DemoLogTest, TruncatedCorruptForeignAndMismatchedLogsAreRefused) {
  const std::string good = Path("good.lcmlog");
  WriteDemoLog(good, RecordDemos("peg", 2, 4), 10, 0.97f);
  const auto bytes = Bytes(good);

  ExpectRefused(Path("missing.lcmlog"), "cannot read");
  const std::string empty = Path("empty.lcmlog");
  Write(empty, {});
  ExpectRefused(empty, "holds no demonstrations");
  // Cut in the middle of the last event.
  const std::string truncated = Path("truncated.lcmlog");
  Write(truncated, {bytes.begin(), bytes.end() - 100});
  ExpectRefused(truncated, "truncated");
  // The first event's data length claims 0x7fffffff bytes (LCM's own reader
  // allocates and reads that: SIGSEGV): refused as truncated, nothing allocated.
  auto huge = bytes;
  huge[24] = 0x7f;
  huge[25] = huge[26] = huge[27] = 0xff;
  const std::string huge_log = Path("huge.lcmlog");
  Write(huge_log, huge);
  ExpectRefused(huge_log, "truncated");
  // Junk between events (LCM's reader would skip it silently).
  auto junk = bytes;
  junk.insert(junk.begin() + static_cast<std::ptrdiff_t>(bytes.size() / 2), 17, 0xAB);
  const std::string corrupt = Path("corrupt.lcmlog");
  Write(corrupt, junk);
  EXPECT_THROW(ReadDemoLog(corrupt), StartupError);
  // Not an LCM log at all.
  const std::string text = Path("text.lcmlog");
  std::ofstream(text) << "this is not an LCM log, just text\n";
  ExpectRefused(text, "not an LCM log");
  // An LCM log of something else (lcm-logger output of another channel).
  const std::string foreign = Path("foreign.lcmlog");
  {
    lcm_eventlog_t* log = lcm_eventlog_create(foreign.c_str(), "w");
    ddpgfd_msgs::actor_stats_t stats{};
    std::vector<uint8_t> data(static_cast<size_t>(stats.getEncodedSize()));
    stats.encode(data.data(), 0, static_cast<int>(data.size()));
    char channel[] = "ACTOR_STATS";
    lcm_eventlog_event_t event{0, 1, 11, static_cast<int32_t>(data.size()), channel, data.data()};
    lcm_eventlog_write_event(log, &event);
    lcm_eventlog_destroy(log);
  }
  ExpectRefused(foreign, "does not belong in a demonstration log");
  // Demonstrations of another task.
  ExpectRefused(good, "not 'drive'", "drive");
}

TEST_F(DemoLogTest, RecordedJointTrajectoryBecomesTheSameEpisodeAsTheDemonstratorsPlan) {
  // The scripted demonstrator's plan, "recorded" at 100 Hz as a robot would
  // (linear between plan points), resampled and run through the converter,
  // reproduces the scripted episode.
  const auto& spec = sim::GetInsertionTask("peg");
  sim::InsertionEnv env(spec);
  sim::InsertionDemonstrator demo(spec);
  auto obs = env.Reset(21);
  demo.Reset(21);
  core::Episode scripted;
  for (int t = 0; t < env.max_steps(); ++t) {
    const auto a = demo.Act(obs);
    const auto r = env.Step(a);
    scripted.steps.push_back({obs, a, r.sparse_reward, r.shaped_reward});
    obs = r.obs;
    if (r.terminated || r.truncated) break;
  }
  ASSERT_EQ(scripted.steps.back().r, 10.0f);
  const auto& plan = demo.plan();
  sim::RecordedTrajectory recorded;
  const double period = sim::InsertionEnv::kControlPeriod;
  for (size_t k = 0; k + 1 < plan.size(); ++k) {
    for (int i = 0; i < 16; ++i) {  // ~100 Hz
      const double u = i / 16.0;
      sim::ArmQ q{};
      for (size_t j = 0; j < 7; ++j) q[j] = (1 - u) * plan[k][j] + u * plan[k + 1][j];
      recorded.time.push_back(3.0 + (static_cast<double>(k) + u) * period);  // its own clock
      recorded.q.push_back(q);
    }
  }
  recorded.time.push_back(3.0 + static_cast<double>(plan.size() - 1) * period);
  recorded.q.push_back(plan.back());
  const auto resampled = sim::ResampleTrajectory(recorded, period);
  ASSERT_EQ(resampled.size(), plan.size());
  for (size_t k = 0; k < plan.size(); ++k) {
    for (size_t j = 0; j < 7; ++j) EXPECT_NEAR(resampled[k][j], plan[k][j], 1e-9);
  }
  const core::Episode converted = EpisodeFromTrajectory("peg", resampled, 21);
  ASSERT_EQ(converted.steps.size(), scripted.steps.size());
  EXPECT_EQ(converted.steps.back().r, 10.0f);
  for (size_t t = 0; t < converted.steps.size(); ++t) {
    for (size_t j = 0; j < 7; ++j) EXPECT_NEAR(converted.steps[t].a[j], scripted.steps[t].a[j], 1e-5) << t;
  }
  EXPECT_THROW(sim::ResampleTrajectory({{1.0, 0.5}, {sim::ArmQ{}, sim::ArmQ{}}}, period), std::invalid_argument);
}

}  // namespace
}  // namespace ddpgfd::msgs
