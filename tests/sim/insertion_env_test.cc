// The MuJoCo insertion tasks: models load and step deterministically, the
// paper's rewards behave, the scripted demonstrator succeeds, and the plug
// cannot be forced through the socket.
#include "sim/insertion_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <utility>

#include "sim/insertion_demonstrator.h"

namespace ddpgfd::sim {
namespace {

struct DemoEpisode {
  std::vector<std::vector<float>> obs;
  std::vector<StepResult> steps;
  std::vector<double> goal_distance;
};

DemoEpisode RunDemo(InsertionEnv& env, InsertionDemonstrator& demo, uint64_t seed) {
  DemoEpisode e;
  e.obs.push_back(env.Reset(seed));
  demo.Reset(seed);
  for (int t = 0; t < env.max_steps(); ++t) {
    e.steps.push_back(env.Step(demo.Act(e.obs.back())));
    e.obs.push_back(e.steps.back().obs);
    e.goal_distance.push_back(env.ComputeRewards().goal_distance);
    if (e.steps.back().terminated || e.steps.back().truncated) break;
  }
  return e;
}

std::array<double, 3> Site(const InsertionEnv& env, const std::string& name) {
  const int id = mj_name2id(env.model(), mjOBJ_SITE, name.c_str());
  return {env.data()->site_xpos[3 * id], env.data()->site_xpos[3 * id + 1], env.data()->site_xpos[3 * id + 2]};
}

// Saturated command that drives every tip site by `offset` (world, m): IK to
// the displaced targets, then the largest joint velocity the action allows.
std::vector<float> PushAction(const InsertionEnv& env, mjData* scratch, const std::array<double, 3>& offset) {
  const mjModel* m = env.model();
  std::vector<SiteTarget> targets;
  for (const auto& tip : env.spec().tips) {
    auto p = Site(env, tip);
    for (size_t k = 0; k < 3; ++k) p[k] += offset[k];
    targets.push_back({mj_name2id(m, mjOBJ_SITE, tip.c_str()), p, 1.0});
  }
  ArmQ q{};
  for (int j = 0; j < 7; ++j) q[static_cast<size_t>(j)] = env.data()->qpos[j];
  std::copy(env.data()->qpos, env.data()->qpos + m->nq, scratch->qpos);
  const IkResult ik = SolveIk(m, scratch, q, targets, q);
  std::vector<float> a(7);
  double largest = 1e-12;
  for (size_t j = 0; j < 7; ++j) largest = std::max(largest, std::abs(ik.q[j] - q[j]));
  for (size_t j = 0; j < 7; ++j) a[j] = static_cast<float>((ik.q[j] - q[j]) / largest);  // max |a| = 1
  return a;
}

class InsertionTaskTest : public ::testing::TestWithParam<std::string> {
 protected:
  InsertionEnv env_{GetInsertionTask(GetParam())};
  InsertionDemonstrator demo_{GetInsertionTask(GetParam())};
};

TEST_P(InsertionTaskTest, MeasuredArmAndSceneGiveTheSimulatorsObservationAndRewards) {
  // The robot actor's source of state: the arm as measured (q, q', torques)
  // and the socket from SCENE_STATE, put into another copy of the model,
  // must observe and reward exactly what the simulator does for that state.
  // Peg and drive hold their plug rigidly in the grasp; clip's hinges and
  // cable's capsules are taken at rest by forward kinematics, so only the
  // arm's part is compared for them.
  const bool rigid = GetParam() == "peg" || GetParam() == "drive";
  env_.Reset(17);
  demo_.Reset(17);
  std::vector<float> obs = env_.Observe();
  for (int t = 0; t < 8; ++t) obs = env_.Step(demo_.Act(obs)).obs;
  InsertionEnv robot(GetInsertionTask(GetParam()));
  robot.Reset(999);  // another scene: every part of it must come from the measurement
  robot.SetSocketPose(env_.socket_pose());
  InsertionEnv::MeasuredArm arm;
  for (size_t j = 0; j < 7; ++j) {
    arm.q[j] = env_.data()->qpos[env_.model()->jnt_qposadr[j]];
    arm.qd[j] = env_.data()->qvel[env_.model()->jnt_dofadr[j]];
    arm.tau[j] = env_.data()->actuator_force[j];
  }
  robot.SetMeasuredArm(arm);
  const std::vector<float> measured = robot.Observe();
  ASSERT_EQ(measured.size(), obs.size());
  for (size_t i = 0; i < 28; ++i) EXPECT_FLOAT_EQ(measured[i], obs[i]) << i;  // arm and socket
  if (rigid) {
    for (size_t i = 28; i < 35; ++i) EXPECT_NEAR(measured[i], obs[i], 2e-3) << i;  // plug (peg: free about its axis)
    EXPECT_NEAR(robot.ComputeRewards().goal_distance, env_.ComputeRewards().goal_distance, 1e-3);
  }
  // The next simulated step reports the servos' forces again, not the measured torques.
  robot.Step(std::vector<float>(7, 0.0f));
  EXPECT_EQ(robot.Observe()[14], static_cast<float>(robot.data()->actuator_force[0]));
}

TEST_P(InsertionTaskTest, PlaceSocketMovesOnlyTheSocketAsResetWould) {
  env_.Reset(5);
  const auto reset_pose = env_.socket_pose();
  env_.Reset(6);
  std::array<double, 7> q{};
  for (size_t j = 0; j < 7; ++j) q[j] = env_.data()->qpos[j];
  env_.PlaceSocket(5);
  for (size_t i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(env_.socket_pose().pos[i], reset_pose.pos[i]) << i;
  for (size_t i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(env_.socket_pose().quat[i], reset_pose.quat[i]) << i;
  for (size_t j = 0; j < 7; ++j) EXPECT_EQ(env_.data()->qpos[j], q[j]) << j;  // the arm stays
  // And the observation's socket follows (world pose after kinematics; float).
  const auto obs = env_.Observe();
  EXPECT_NEAR(obs[21], reset_pose.pos[0], 1e-6);
  EXPECT_NEAR(obs[22], reset_pose.pos[1], 1e-6);
}

TEST_P(InsertionTaskTest, LoadsStepsAndRepeatsBitForBit) {
  EXPECT_EQ(env_.obs_dim(), 35);
  EXPECT_EQ(env_.act_dim(), 7);
  EXPECT_EQ(env_.max_steps(), 30);
  EXPECT_EQ(env_.physics_per_control(), 83);  // 1/6 s of 2 ms steps
  const DemoEpisode a = RunDemo(env_, demo_, 42);
  InsertionEnv other(GetInsertionTask(GetParam()));
  InsertionDemonstrator other_demo(GetInsertionTask(GetParam()));
  const DemoEpisode b = RunDemo(other, other_demo, 42);
  ASSERT_EQ(a.obs.size(), b.obs.size());
  for (size_t t = 0; t < a.obs.size(); ++t) EXPECT_EQ(a.obs[t], b.obs[t]) << "step " << t;
  const DemoEpisode c = RunDemo(env_, demo_, 43);  // another seed: another socket pose
  EXPECT_NE(a.obs[0], c.obs[0]);
  EXPECT_NE(a.obs[1], a.obs[0]);  // it moved
}

TEST_P(InsertionTaskTest, SparseRewardFiresOnlyUnderEpsilonAndEndsTheEpisode) {
  const double eps = env_.spec().sparse_eps;
  for (uint64_t seed = 0; seed < 5; ++seed) {
    const DemoEpisode e = RunDemo(env_, demo_, seed);
    for (size_t t = 0; t < e.steps.size(); ++t) {
      const bool under = e.goal_distance[t] < eps;
      EXPECT_EQ(e.steps[t].sparse_reward, under ? 10.0f : 0.0f) << "seed " << seed << " step " << t;
      EXPECT_EQ(e.steps[t].terminated, under);
      EXPECT_EQ(e.steps[t].success, under);
      if (under) {
        EXPECT_EQ(t + 1, e.steps.size());  // nothing after the goal
      }
    }
  }
  // Random flailing never gets there: no reward at all.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  env_.Reset(7);
  for (int t = 0; t < env_.max_steps(); ++t) {
    std::vector<float> a(7);
    for (auto& x : a) x = u(rng);
    const StepResult r = env_.Step(a);
    EXPECT_EQ(r.sparse_reward, 0.0f);
    EXPECT_EQ(r.truncated, t == env_.max_steps() - 1);
  }
}

TEST_P(InsertionTaskTest, ShapedRewardStaysInUnitIntervalAndRisesAlongADemonstration) {
  for (uint64_t seed = 0; seed < 5; ++seed) {
    const DemoEpisode e = RunDemo(env_, demo_, seed);
    ASSERT_TRUE(e.steps.back().success) << "seed " << seed;
    float previous = -1.0f;
    int drops = 0;
    for (const StepResult& s : e.steps) {
      EXPECT_GE(s.shaped_reward, 0.0f);
      EXPECT_LE(s.shaped_reward, 1.0f);
      if (s.shaped_reward < previous - 0.03f) ++drops;  // the wobble may cost a little, never much
      previous = s.shaped_reward;
    }
    EXPECT_EQ(drops, 0) << "seed " << seed;
    EXPECT_LT(e.steps.front().shaped_reward, 0.35f);
    // Just under eps at the last step: r(eps) = ln(2 c_zero / (2 eps)) / ln(2 c_zero / eps), 0.853 - 0.862
    // for the four tasks (rewards_test), and more the deeper the plug went.
    EXPECT_GT(e.steps.back().shaped_reward, 0.85f);
  }
}

TEST_P(InsertionTaskTest, ScriptedDemonstratorSucceedsOn95PercentOfSeeds) {
  int successes = 0;
  double steps = 0;
  for (uint64_t seed = 1000; seed < 1100; ++seed) {
    const DemoEpisode e = RunDemo(env_, demo_, seed);
    if (e.steps.back().success) {
      ++successes;
      steps += static_cast<double>(e.steps.size());
    }
  }
  EXPECT_GE(successes, 95);
  const double mean_steps = steps / successes;
  EXPECT_GT(mean_steps, 18.0);  // about 25, as the paper's demonstrations
  EXPECT_LT(mean_steps, 28.0);
}

// The socket's hole in its own frame (sim/models/make_sockets.py): half
// widths, floor top and rim height.
struct Hole {
  double wx, wy, floor, rim, wall;
};
Hole HoleOf(const std::string& task) {
  if (task == "drive") return {0.036, 0.006, 0.03, 0.09, 0.02};
  if (task == "clip") return {0.009, 0.005, 0.03, 0.06, 0.02};
  return {0.011, 0.011, 0.03, 0.08, 0.03};  // peg, cable
}

// No plug tip site is inside the socket's material: within its footprint, a
// tip below the rim is in the hole, and above the floor.
// Returns whether some tip was over the socket's footprint.
bool ExpectNothingThroughTheSocket(const InsertionEnv& env, const Hole& hole, int step) {
  bool any_over = false;
  const mjData* d = env.data();
  const int socket = mj_name2id(env.model(), mjOBJ_BODY, "socket");
  for (const auto& name : env.spec().tips) {
    const auto world = Site(env, name);
    double rel[3], local[3];
    for (int k = 0; k < 3; ++k) rel[k] = world[static_cast<size_t>(k)] - d->xpos[3 * socket + k];
    mju_mulMatTVec(local, d->xmat + 9 * socket, rel, 3, 3);
    const bool over_socket = std::abs(local[0]) < hole.wx + hole.wall - 0.003 && std::abs(local[1]) < hole.wy + hole.wall - 0.003;
    if (!over_socket) continue;
    any_over = true;
    EXPECT_GT(local[2], hole.floor - 0.003) << name << " through the floor at step " << step;
    if (local[2] < hole.rim - 0.003) {
      EXPECT_LT(std::abs(local[0]), hole.wx + 0.003) << name << " inside a wall at step " << step;
      EXPECT_LT(std::abs(local[1]), hole.wy + 0.003) << name << " inside a wall at step " << step;
    }
  }
  return any_over;
}

TEST_P(InsertionTaskTest, PlugCannotBeForcedThroughTheSocket) {
  DataPtr scratch(mj_makeData(env_.model()));
  const Hole hole = HoleOf(GetParam());
  auto push = [&](const std::array<double, 3>& offset) {
    const auto a = PushAction(env_, scratch.get(), offset);
    std::array<double, 7> v{};
    for (size_t j = 0; j < 7; ++j) v[j] = InsertionEnv::kActionScale * a[j];
    env_.StepPhysics(v);
  };
  // Inside the socket: the demonstration up to just before the goal, then
  // full command down, then sideways, for whole episodes.
  for (const std::array<double, 3>& offset : {std::array<double, 3>{0, 0, -0.2}, {0.2, 0, 0}, {0, -0.2, 0}}) {
    auto obs = env_.Reset(11);
    demo_.Reset(11);
    for (int t = 0; t < env_.max_steps(); ++t) {
      const auto a = demo_.Act(obs);
      if (env_.ComputeRewards().goal_distance < 2.5 * env_.spec().sparse_eps) break;
      obs = env_.Step(a).obs;
    }
    ASSERT_LT(env_.ComputeRewards().goal_distance, 2.5 * env_.spec().sparse_eps) << "the demonstration did not get in";
    for (int t = 0; t < env_.max_steps(); ++t) {
      push(offset);
      EXPECT_TRUE(ExpectNothingThroughTheSocket(env_, hole, t) || t > 0);  // starts in the hole
    }
  }
  // From above, onto the middle of a wall beside the hole: over it first,
  // then full command down for a whole episode.
  env_.Reset(12);
  const auto opening = Site(env_, env_.spec().openings[0]);
  const double beside = hole.wy + hole.wall / 2;
  int pressed = 0;  // pushing steps with the plug over the socket: the check is not vacuous
  for (int t = 0; t < 2 * env_.max_steps(); ++t) {
    const auto tip = Site(env_, env_.spec().tips[0]);
    const double height = t < env_.max_steps() ? opening[2] + 0.03 - tip[2] : -0.2;
    const std::array<double, 3> to{opening[0] - tip[0], opening[1] + beside - tip[1], height};
    if (t < env_.max_steps()) {
      env_.Step(PushAction(env_, scratch.get(), {0.3 * to[0], 0.3 * to[1], 0.3 * to[2]}));  // settle over the wall
      ExpectNothingThroughTheSocket(env_, hole, t);
    } else {
      push(to);
      pressed += ExpectNothingThroughTheSocket(env_, hole, t) ? 1 : 0;
    }
  }
  EXPECT_GE(pressed, 5);
}

// What a demonstration looked like, measured on the plug's first tip site.
struct DemoManner {
  bool success = false;
  int steps = 0;
  int stops = 0;              // steps moving < 3 mm while > 2 cm above the opening
  double arrival_off = 0.0;   // m from the opening's axis when first within 1 cm above it
};

DemoManner MeasureDemo(InsertionEnv& env, InsertionDemonstrator& demo, uint64_t seed) {
  DemoManner r;
  std::vector<float> obs = env.Reset(seed);
  demo.Reset(seed);
  const auto goal = Site(env, "goal0"), opening = Site(env, "opening0");
  std::array<double, 3> axis{};
  double norm = 0;
  for (size_t k = 0; k < 3; ++k) norm += (opening[k] - goal[k]) * (opening[k] - goal[k]);
  for (size_t k = 0; k < 3; ++k) axis[k] = (opening[k] - goal[k]) / std::sqrt(norm);
  auto height_and_off = [&](const std::array<double, 3>& p) {
    double h = 0;
    for (size_t k = 0; k < 3; ++k) h += (p[k] - opening[k]) * axis[k];
    double off = 0;
    for (size_t k = 0; k < 3; ++k) off += std::pow(p[k] - opening[k] - h * axis[k], 2);
    return std::pair{h, std::sqrt(off)};
  };
  bool arrived = false;
  auto tip = Site(env, "tip0");
  for (int t = 0; t < env.max_steps(); ++t) {
    const StepResult s = env.Step(demo.Act(obs));
    obs = s.obs;
    ++r.steps;
    const auto now = Site(env, "tip0");
    double moved = 0;
    for (size_t k = 0; k < 3; ++k) moved += (now[k] - tip[k]) * (now[k] - tip[k]);
    const auto [h, off] = height_and_off(now);
    if (h > 0.02 && std::sqrt(moved) < 0.003) ++r.stops;
    if (!arrived && h < 0.01) {
      arrived = true;
      r.arrival_off = off;
    }
    tip = now;
    if (s.terminated || s.truncated) {
      r.success = s.success;
      break;
    }
  }
  return r;
}

TEST(DemoStyleTest, DriveDemonstrationsAreSlowHesitantAndImpreciseYetSucceed) {
  // The paper's drive demonstrations were poor. Drive's style against the
  // default (fair) style on the same task and seeds: by design +1 stop and +2
  // correcting steps and ~6% slower (>= 3 steps longer), 3-5 mm off the axis
  // on arrival (fair: aims at the axis, wobble there <= 0.3 mm), and still
  // inside the 30-step episode.
  InsertionTaskSpec poor = GetInsertionTask("drive");
  InsertionTaskSpec fair = poor;
  fair.demo = InsertionTaskSpec::DemoStyle{};
  ASSERT_GT(poor.demo.hesitations, 0);
  InsertionEnv env(poor);
  InsertionDemonstrator poor_demo(poor), fair_demo(fair);
  struct Totals {
    int successes = 0, episodes = 0;
    double steps = 0, stops = 0, off = 0;
  } p, f;
  for (uint64_t seed = 2000; seed < 2060; ++seed) {
    for (auto [demo, tot] : {std::pair{&poor_demo, &p}, std::pair{&fair_demo, &f}}) {
      const DemoManner m = MeasureDemo(env, *demo, seed);
      ++tot->episodes;
      tot->stops += m.stops;
      tot->off += m.arrival_off;
      if (m.success) {
        ++tot->successes;
        tot->steps += m.steps;
      }
    }
  }
  const double n = p.episodes;
  std::printf("poor: %d/%d, %.2f steps, %.2f stops, %.2f mm off; fair: %d/%d, %.2f steps, %.2f stops, %.2f mm off\n",
              p.successes, p.episodes, p.steps / p.successes, p.stops / n, 1e3 * p.off / n, f.successes, f.episodes,
              f.steps / f.successes, f.stops / n, 1e3 * f.off / n);
  EXPECT_GE(p.successes, 0.9 * n);  // poor, still demonstrations
  EXPECT_GE(f.successes, 0.95 * n);
  EXPECT_GE(p.steps / p.successes, f.steps / f.successes + 3.0);
  EXPECT_GE(p.stops / n, f.stops / n + 0.8);
  EXPECT_GT(p.off / n, 0.0025);
  EXPECT_LT(f.off / n, 0.0015);
}

TEST(PlugJointsTest, ClipsProngsSpreadOverTheRibAndCablesBallJointsReadAsAngles) {
  // Drive's plug is rigid; peg's spins about its axis (peg_plug.xml).
  InsertionEnv drive(GetInsertionTask("drive"));
  drive.Reset(1);
  EXPECT_TRUE(drive.plug_joint_names().empty());
  EXPECT_TRUE(drive.PlugJointPositions().empty());
  InsertionEnv peg(GetInsertionTask("peg"));
  peg.Reset(1);
  EXPECT_EQ(peg.plug_joint_names(), std::vector<std::string>{"plug_spin"});
  EXPECT_EQ(peg.PlugJointPositions().size(), 1u);
  // Clip (clip_plug.xml): two prongs on hinges about y, springs at rest at
  // springref -0.1 (prong_p, at +x) and +0.1 rad (prong_n), so each tip leans
  // 4 mm inward and the inner faces (3 mm thick prongs, hinges 12 mm apart)
  // are 1 mm apart. Inserted, they straddle the 4 mm rib (clip_socket.xml's
  // post): 3 mm more between the tips, ~0.075 rad on 40 mm prongs, less what
  // MuJoCo's soft contacts let in (<= 0.5 mm a side): >= 0.05 rad together,
  // and neither bent inward (prong_p up from -0.1, prong_n down from +0.1).
  InsertionEnv clip(GetInsertionTask("clip"));
  ASSERT_EQ(clip.plug_joint_names(), (std::vector<std::string>{"prong_p", "prong_n"}));
  clip.Reset(3);
  for (int t = 0; t < 3; ++t) clip.Step(std::vector<float>(InsertionEnv::kArmDofs, 0.0f));  // in free air: the springs settle
  std::vector<double> rest = clip.PlugJointPositions();
  ASSERT_EQ(rest.size(), 2u);
  EXPECT_NEAR(rest[0], -0.1, 0.01);
  EXPECT_NEAR(rest[1], 0.1, 0.01);
  InsertionDemonstrator demo(GetInsertionTask("clip"));
  int inserted = 0;
  for (uint64_t seed = 0; seed < 5; ++seed) {
    const DemoEpisode e = RunDemo(clip, demo, seed);
    if (!e.steps.back().success) continue;
    ++inserted;
    const std::vector<double> q = clip.PlugJointPositions();
    const double out_p = q[0] - rest[0], out_n = rest[1] - q[1];
    EXPECT_GT(out_p, 0.0) << "seed " << seed;
    EXPECT_GT(out_n, 0.0) << "seed " << seed;
    EXPECT_GT(out_p + out_n, 0.05) << "seed " << seed << ": " << q[0] << " " << q[1];
  }
  EXPECT_GE(inserted, 4);
  // Cable (cable_plug.xml): 20 links on ball joints between the flange and the plug. A ball's quaternion (w, v) is
  // a turn by 2 acos(|w|); (-w, -v) is the same turn.
  InsertionEnv cable(GetInsertionTask("cable"));
  ASSERT_EQ(cable.plug_joint_names().size(), 20u);
  EXPECT_EQ(cable.plug_joint_names().back(), "cable19");
  EXPECT_EQ(cable.plug_joint_names().front(), "cable0");
  cable.Reset(1);
  const int adr = cable.model()->jnt_qposadr[mj_name2id(cable.model(), mjOBJ_JOINT, "cable0")];
  double* q = cable.mutable_data()->qpos + adr;
  for (double sign : {1.0, -1.0}) {
    // 0.3 rad about the unit axis (0.6, 0, 0.8).
    q[0] = sign * std::cos(0.15);
    q[1] = sign * 0.6 * std::sin(0.15);
    q[2] = 0.0;
    q[3] = sign * 0.8 * std::sin(0.15);
    EXPECT_NEAR(cable.PlugJointPositions()[0], 0.3, 1e-9) << "sign " << sign;
  }
}

INSTANTIATE_TEST_SUITE_P(Tasks, InsertionTaskTest, ::testing::Values("peg", "drive", "clip", "cable"));

}  // namespace
}  // namespace ddpgfd::sim
