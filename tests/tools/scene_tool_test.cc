// `ddpgfd scene` (RunSceneTool) on the in-process bus: it publishes the
// calibrated socket pose signed with the operator key (source CALIBRATION,
// the quaternion normalised) and, with --accept-resets, answers a robot
// actor's signed SCENE_RESET with that request's reset_id and session; a
// forged request (not the actor key) goes unanswered. Bad poses are refused.
#include "tools/robot/scene_tool.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "common/error.h"
#include "common/time.h"
#include "msgs/robot_bus_auth.h"
#include "msgs/robot_bus_endpoint.h"

namespace ddpgfd::robot_tools {
namespace {

namespace fs = std::filesystem;
using ddpgfd_msgs::scene_reset_t;
using ddpgfd_msgs::scene_state_t;

TEST(SceneTool, PublishesThePoseAndAnswersAnAuthenticResetOnly) {
  const fs::path dir = fs::temp_directory_path() / ("ddpgfd-scene-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string keys = (dir / "robot.keys").string();
  ASSERT_TRUE(msgs::WriteNewKeyFile(keys).ok());
  const msgs::Key operator_key = msgs::RoleKey(keys, "operator"), actor_key = msgs::RoleKey(keys, "actor");
  bus::BusConfig config;
  config.transport = bus::TransportKind::kInProcess;
  bus::Bus bus(config);
  std::mutex mutex;
  std::vector<scene_state_t> scenes;
  auto sub = bus.Subscribe<scene_state_t>(bus::kSceneState, [&](const scene_state_t& m) {
    std::lock_guard lock(mutex);
    scenes.push_back(m);
  });
  SceneToolOptions o;
  o.key_file = keys;
  o.pose = {0.6, 0.1, 0.0, 2.0, 0.0, 0.0, 0.0};  // a quaternion of length 2: normalised to (1, 0, 0, 0)
  o.rate_hz = 20;
  o.accept_resets = true;
  o.seconds = 2.0;
  int64_t answered = 0;
  std::thread tool([&] { answered = RunSceneTool(bus, o); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto publisher = bus.MakePublisher(bus::kSceneReset);
  // A forged request (signed with the operator's key, not an actor's): no answer.
  msgs::SignedSender<scene_reset_t> forger(bus::kSceneReset.name, operator_key, 9, NowUtime());
  scene_reset_t forged{};
  forged.reset_id = 5;
  forger.Stamp(forged, NowUtime());
  publisher.PublishBestEffort(forged);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  // An actor's request: answered with its reset_id and session.
  msgs::SignedSender<scene_reset_t> actor(bus::kSceneReset.name, actor_key, 500, 777);
  scene_reset_t request{};
  request.reset_id = 3;
  request.seed = 42;
  actor.Stamp(request, NowUtime());
  publisher.PublishBestEffort(request);
  tool.join();
  EXPECT_EQ(answered, 1);
  std::lock_guard lock(mutex);
  ASSERT_GT(scenes.size(), 20u);  // 20 Hz for 2 s
  bool saw_forged_answer = false, saw_answer = false;
  for (const auto& m : scenes) {
    EXPECT_TRUE(msgs::MessageMacMatches(m, bus::kSceneState.name, operator_key));
    EXPECT_EQ(m.source, +scene_state_t::SOURCE_CALIBRATION);
    EXPECT_DOUBLE_EQ(m.socket_pos[0], 0.6);
    EXPECT_DOUBLE_EQ(m.socket_quat[0], 1.0);
    EXPECT_TRUE(msgs::FiniteValues(m));
    saw_forged_answer |= m.reset_id == 5;
    if (m.reset_id == 3) {
      saw_answer = true;
      EXPECT_EQ(m.requester_session_id, 777);
    }
  }
  EXPECT_FALSE(saw_forged_answer);
  EXPECT_TRUE(saw_answer);
  EXPECT_EQ(scenes.back().reset_id, 3);  // and it keeps saying so
  fs::remove_all(dir);
}

TEST(SceneTool, BadPosesAreRefusedWithTheReason) {
  EXPECT_THROW(CheckedScenePose({0.6, 0, 0, 0, 0, 0, 0}, "p"), StartupError);                  // zero quaternion
  EXPECT_THROW(CheckedScenePose({5.0, 0, 0, 1, 0, 0, 0}, "p"), StartupError);                  // 5 m away
  EXPECT_THROW(CheckedScenePose({std::nan(""), 0, 0, 1, 0, 0, 0}, "p"), StartupError);         // not finite
  const auto p = CheckedScenePose({0.5, 0, 0, 0, 0, 0, 3.0}, "p");
  EXPECT_DOUBLE_EQ(p[6], 1.0);
}

}  // namespace
}  // namespace ddpgfd::robot_tools
