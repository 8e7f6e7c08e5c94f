// `ddpgfd demos --from-log`: a recorded log of a scripted insertion (the
// twin's physics stepped at 1 ms, every step's state as a ROBOT_STATE event,
// the scene as SCENE_STATE, a still arm first as a person's recording has)
// converts into one demonstration whose actions, replayed through the
// simulator from the same start and socket, reach the goal. Truncated,
// foreign and motionless logs fail with a line that says why.
#include "tools/demos/robot_log_demos.h"

#include <gtest/gtest.h>
#include <lcm/eventlog.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "common/error.h"
#include "lcmtypes/ddpgfd_msgs/actor_stats_t.hpp"
#include "lcmtypes/ddpgfd_msgs/robot_state_t.hpp"
#include "lcmtypes/ddpgfd_msgs/scene_state_t.hpp"
#include "sim/insertion_demonstrator.h"
#include "sim/insertion_env.h"
#include "sim/trajectory_follower.h"

namespace ddpgfd::demos {
namespace {

namespace fs = std::filesystem;

class Log {
 public:
  explicit Log(const std::string& path) : log_(lcm_eventlog_create(path.c_str(), "w")) {}
  ~Log() { lcm_eventlog_destroy(log_); }
  template <typename T>
  void Add(const std::string& channel, const T& m, int64_t utime) {
    std::vector<uint8_t> data(static_cast<size_t>(m.getEncodedSize()));
    m.encode(data.data(), 0, static_cast<int>(data.size()));
    std::vector<char> name(channel.begin(), channel.end());
    name.push_back('\0');
    lcm_eventlog_event_t e{0, utime, static_cast<int32_t>(channel.size()), static_cast<int32_t>(data.size()), name.data(),
                           data.data()};
    lcm_eventlog_write_event(log_, &e);
  }

 private:
  lcm_eventlog_t* log_;
};

ddpgfd_msgs::robot_state_t StateOf(const sim::InsertionEnv& env, int64_t utime) {
  ddpgfd_msgs::robot_state_t s{};
  s.utime = utime;
  const mjModel* m = env.model();
  const mjData* d = env.data();
  for (int j = 0; j < 7; ++j) {
    s.q[j] = d->qpos[m->jnt_qposadr[j]];
    s.qd[j] = d->qvel[m->jnt_dofadr[j]];
    s.tau[j] = d->actuator_force[j];
  }
  return s;
}

class RobotLogDemosTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ddpgfd-robotlog-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  // The scripted demonstrator inserting the peg from `seed`'s scene, recorded
  // at 1 kHz after 0.5 s of a still arm; returns the number of control steps
  // it took (0: it failed).
  int RecordScriptedInsertion(const std::string& path, uint64_t seed, bool with_scene = true) {
    const auto& spec = sim::GetInsertionTask("peg");
    sim::InsertionEnv env(spec);
    env.SetPhysicsTimestep(0.001);
    sim::InsertionDemonstrator demonstrator(spec);
    std::vector<float> obs = env.Reset(seed);
    demonstrator.Reset(seed);
    Log log(path);
    int64_t utime = 1'700'000'000'000'000;
    if (with_scene) {
      ddpgfd_msgs::scene_state_t scene{};
      scene.source = ddpgfd_msgs::scene_state_t::SOURCE_TWIN;
      scene.reset_id = 1;
      const auto pose = env.socket_pose();
      std::copy(pose.pos.begin(), pose.pos.end(), std::begin(scene.socket_pos));
      std::copy(pose.quat.begin(), pose.quat.end(), std::begin(scene.socket_quat));
      log.Add("SCENE_STATE", scene, utime);
    }
    for (int k = 0; k < 500; ++k) {
      utime += 1000;
      log.Add("ROBOT_STATE", StateOf(env, utime), utime);
    }
    for (int t = 0; t < env.max_steps(); ++t) {
      const auto a = demonstrator.Act(obs);
      std::array<double, 7> qd{};
      for (size_t j = 0; j < 7; ++j) qd[j] = sim::InsertionEnv::kActionScale * std::clamp(a[j], -1.0f, 1.0f);
      for (int k = 0; k < env.physics_per_control(); ++k) {
        env.StepPhysicsOnce(qd);
        utime += 1000;
        log.Add("ROBOT_STATE", StateOf(env, utime), utime);
      }
      obs = env.Observe();
      if (env.ComputeRewards().success) return t + 1;
    }
    return 0;
  }

  fs::path dir_;
};

TEST_F(RobotLogDemosTest, ScriptedInsertionConvertsIntoActionsThatReachTheGoal) {
  const std::string path = Path("session.lcmlog");
  const int scripted_steps = RecordScriptedInsertion(path, 11);
  ASSERT_GT(scripted_steps, 0) << "the scripted demonstrator must insert from seed 11";
  RobotLogSummary summary;
  const core::DemoSet set = DemosFromRobotLog(path, "peg", &summary);
  EXPECT_EQ(summary.scene_states, 1);
  EXPECT_EQ(summary.segments, 1);
  ASSERT_EQ(set.episodes.size(), 1u);
  const core::Episode& e = set.episodes[0];
  EXPECT_TRUE(e.terminated);
  // Sampled at the control period from the start of the motion: as many
  // steps as the demonstrator took, give or take the one the sampling phase costs.
  EXPECT_NEAR(static_cast<double>(e.steps.size()), scripted_steps, 1.0);
  EXPECT_FLOAT_EQ(e.steps.back().r, 10.0f);  // the sparse reward at the goal
  for (size_t t = 0; t + 1 < e.steps.size(); ++t) EXPECT_EQ(e.steps[t].r, 0.0f) << t;
  // The observation's socket pose is the scene's.
  sim::InsertionEnv scene(sim::GetInsertionTask("peg"));
  scene.Reset(11);
  EXPECT_NEAR(e.steps[0].s[21], scene.socket_pose().pos[0], 1e-6);
  EXPECT_NEAR(e.steps[0].s[22], scene.socket_pose().pos[1], 1e-6);

  // Replayed through the P-controller in the simulator -- from the recorded
  // start, in the same scene, tracking the converted episode's joint
  // positions as its reference -- the episode reaches the goal.
  sim::InsertionEnv replay(sim::GetInsertionTask("peg"));
  replay.Reset(11);
  std::vector<sim::ArmQ> reference;
  auto joints = [](const std::vector<float>& obs) {
    sim::ArmQ q{};
    for (size_t j = 0; j < 7; ++j) q[j] = obs[j];
    return q;
  };
  for (const auto& step : e.steps) reference.push_back(joints(step.s));
  reference.push_back(joints(e.final_obs));
  sim::TrajectoryFollower follower(reference, sim::InsertionEnv::kControlPeriod, sim::InsertionEnv::kActionScale);
  std::vector<float> obs = replay.SetArmPose(reference.front());
  bool reached = false;
  for (int t = 0; t < replay.max_steps() && !reached; ++t) {
    const sim::StepResult r = replay.Step(follower.Act(obs));
    obs = r.obs;
    reached = r.success;
  }
  EXPECT_TRUE(reached) << "goal distance at the end " << replay.ComputeRewards().goal_distance;
  // The converted actions are that P-controller's, applied to the recorded
  // states (the converter's reference is the recorded doubles, this one the
  // observations' floats: 1e-7 rad / (1/6 s * 0.3 rad/s) ~ 2e-6 apart).
  sim::TrajectoryFollower same(reference, sim::InsertionEnv::kControlPeriod, sim::InsertionEnv::kActionScale);
  for (size_t t = 0; t < e.steps.size(); ++t) {
    const std::vector<float> a = same.Act(e.steps[t].s);
    for (size_t j = 0; j < 7; ++j) EXPECT_NEAR(e.steps[t].a[j], a[j], 1e-5) << t << " " << j;
  }
}

TEST_F(RobotLogDemosTest, TruncatedForeignAndMotionlessLogsAreRefusedWithTheReason) {
  auto refused = [](const std::string& path, const std::string& why) {
    try {
      DemosFromRobotLog(path, "peg");
      ADD_FAILURE() << path << " was accepted";
    } catch (const StartupError& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  const std::string good = Path("good.lcmlog");
  ASSERT_GT(RecordScriptedInsertion(good, 11), 0);
  // Cut inside an event.
  std::ifstream in(good, std::ios::binary);
  std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::string cut = Path("cut.lcmlog");
  std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() - 7));
  refused(cut, "truncated");
  // Not an event log.
  std::ofstream(Path("text.lcmlog")) << "not an LCM log\n";
  refused(Path("text.lcmlog"), "not an LCM event log");
  // A log of other channels.
  {
    Log log(Path("foreign.lcmlog"));
    log.Add("ACTOR_STATS", ddpgfd_msgs::actor_stats_t{}, 1);
  }
  refused(Path("foreign.lcmlog"), "holds no ROBOT_STATE");
  // Arm motion without the scene.
  ASSERT_GT(RecordScriptedInsertion(Path("no-scene.lcmlog"), 11, false), 0);
  refused(Path("no-scene.lcmlog"), "no SCENE_STATE");
  // A scene and a still arm only.
  {
    Log log(Path("still.lcmlog"));
    ddpgfd_msgs::scene_state_t scene{};
    scene.socket_quat[0] = 1;
    log.Add("SCENE_STATE", scene, 1);
    sim::InsertionEnv env(sim::GetInsertionTask("peg"));
    env.Reset(3);
    for (int k = 0; k < 100; ++k) log.Add("ROBOT_STATE", StateOf(env, 1000 * (k + 1)), 1000 * (k + 1));
  }
  refused(Path("still.lcmlog"), "1 without motion");
  // A ROBOT_STATE event that is not one (another type's bytes on the channel).
  {
    Log log(Path("wrongtype.lcmlog"));
    log.Add("ROBOT_STATE", ddpgfd_msgs::actor_stats_t{}, 1);
  }
  refused(Path("wrongtype.lcmlog"), "is not a valid ddpgfd_msgs.robot_state_t");
}

}  // namespace
}  // namespace ddpgfd::demos
