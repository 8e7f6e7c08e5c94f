// The rewards' values and how episodes end, against numbers worked out by
// hand from docs/SIMULATION.md (the paper's formulas, our constants and the
// sockets' site positions in sim/models), not from the code under test.
//
// Shaped reward: r(c) = min(1, max(0, -alpha ln(beta c))), beta = 1 / c_zero,
// alpha = 1 / ln(c_zero / c_one), c_one = eps / 2, so r(c) = ln(c_zero / c) /
// ln(2 c_zero / eps) between the two ends. Socket depth |g_i - o_i| per site:
// peg and cable 0.05 m (2 sites, D = 0.10), drive 0.06 m (3 sites, D = 0.18),
// clip 0.03 m (3 sites, D = 0.09).
#include <gtest/gtest.h>

#include <cmath>

#include "core/episode.h"
#include "sim/insertion_demonstrator.h"
#include "sim/insertion_env.h"
#include "sim/inverse_kinematics.h"
#include "sim/slot_env.h"

namespace ddpgfd::sim {
namespace {

struct HandValues {
  std::string task;
  int sites;
  double depth;  // |g_i - o_i| per site
  // r at c = eps - 1e-4, eps + 1e-4, half-way down (c = D / 2), at the opening
  // (c = D), 4 cm above it (c = D + sites * 0.04); r = 0 from h = (c_zero - D) / sites.
  double below_eps, above_eps, half_way, opening, above_4cm, zero_from_h;
};

// peg:   ln(0.6 / 0.0099) / ln(120) = 4.104395 / 4.787492 = 0.857316;
//        ln(0.6 / 0.0101) / ln(120) = 0.853139; ln(12) / ln(120) = 0.519041;
//        ln(6) / ln(120) = 0.374258; ln(0.6 / 0.18) / ln(120) = 0.251483; h0 = 0.25.
// drive: ln(0.9 / 0.0149) / ln(120) = 0.856614; ln(0.9 / 0.0151) / ln(120) = 0.853829;
//        ln(10) / ln(120) = 0.480959; ln(5) / ln(120) = 0.336176; ln(3) / ln(120) = 0.229476; h0 = 0.24.
// clip:  ln(0.85 / 0.0119) / ln(141.667) = 0.861758; ln(0.85 / 0.0121) / ln(141.667) = 0.858393;
//        ln(0.85 / 0.045) / ln(141.667) = 0.593235; ln(0.85 / 0.09) / ln(141.667) = 0.453303;
//        ln(0.85 / 0.21) / ln(141.667) = 0.282252; h0 = 0.25333.
// cable: as peg (same socket, same constants).
const HandValues kHand[] = {
    {"peg", 2, 0.05, 0.857316, 0.853139, 0.519041, 0.374258, 0.251483, 0.25},
    {"drive", 3, 0.06, 0.856614, 0.853829, 0.480959, 0.336176, 0.229476, 0.24},
    {"clip", 3, 0.03, 0.861758, 0.858393, 0.593235, 0.453303, 0.282252, 0.253333},
    {"cable", 2, 0.05, 0.857316, 0.853139, 0.519041, 0.374258, 0.251483, 0.25},
};

const HandValues& Hand(const std::string& task) {
  for (const auto& h : kHand) {
    if (h.task == task) return h;
  }
  throw std::invalid_argument(task);
}

std::array<double, 3> SitePos(const InsertionEnv& env, const std::string& name) {
  const int id = mj_name2id(env.model(), mjOBJ_SITE, name.c_str());
  return {env.data()->site_xpos[3 * id], env.data()->site_xpos[3 * id + 1], env.data()->site_xpos[3 * id + 2]};
}

class RewardsTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RewardsTest, ShapedRewardFromDistancesInBothPhases) {
  const InsertionTaskSpec& spec = GetInsertionTask(GetParam());
  const HandValues& h = Hand(GetParam());
  const double eps = spec.sparse_eps, D = h.sites * h.depth;
  // Inside (phase 2): c is the distance to the goal; to_opening is ignored.
  EXPECT_DOUBLE_EQ(ShapedReward(spec, 0.0, D, h.sites * h.depth), 1.0);  // at the goal
  EXPECT_DOUBLE_EQ(ShapedReward(spec, eps / 2, D, 0.1), 1.0);           // c_one: the top is reached here
  EXPECT_NEAR(ShapedReward(spec, eps - 1e-4, D, 0.1), h.below_eps, 1e-6);
  EXPECT_NEAR(ShapedReward(spec, eps + 1e-4, D, 0.1), h.above_eps, 1e-6);
  EXPECT_LT(ShapedReward(spec, eps + 1e-4, D, 0.1), 0.87);  // just outside the goal pays clearly less than inside
  EXPECT_NEAR(ShapedReward(spec, D / 2, D, D / 2), h.half_way, 1e-6);
  // At the opening both phases meet: c = D.
  EXPECT_NEAR(ShapedReward(spec, D, D, 0.0), h.opening, 1e-6);
  // Above (phase 1): c = distance to the opening + the depth.
  EXPECT_NEAR(ShapedReward(spec, D + h.sites * 0.04, D, h.sites * 0.04), h.above_4cm, 1e-6);
  EXPECT_DOUBLE_EQ(ShapedReward(spec, D + h.sites * (h.zero_from_h + 0.01), D, h.sites * (h.zero_from_h + 0.01)), 0.0);
  EXPECT_GT(ShapedReward(spec, D + h.sites * (h.zero_from_h - 0.01), D, h.sites * (h.zero_from_h - 0.01)), 0.0);
}

// The arm put by inverse kinematics where every tip site is at its goal site
// moved `d` towards its opening (d < 0: `-d` above the opening, along the same
// axis), and by `shift` (world, m) besides. Returns the largest tip's distance
// from its target.
double PlaceTips(InsertionEnv& env, double d_below_opening_or_goal, bool from_goal,
                 const std::array<double, 3>& shift = {}) {
  const mjModel* m = env.model();
  const InsertionTaskSpec& spec = env.spec();
  std::vector<SiteTarget> targets;
  for (size_t i = 0; i < spec.tips.size(); ++i) {
    const auto g = SitePos(env, spec.goals[i]), o = SitePos(env, spec.openings[i]);
    std::array<double, 3> axis{};
    const double len = std::hypot(o[0] - g[0], o[1] - g[1], o[2] - g[2]);
    for (size_t k = 0; k < 3; ++k) axis[k] = (o[k] - g[k]) / len;
    std::array<double, 3> p{};
    for (size_t k = 0; k < 3; ++k) p[k] = (from_goal ? g[k] : o[k]) + d_below_opening_or_goal * axis[k] + shift[k];
    targets.push_back({mj_name2id(m, mjOBJ_SITE, spec.tips[i].c_str()), p, 1.0});
  }
  DataPtr scratch(mj_makeData(m));
  std::copy(env.data()->qpos, env.data()->qpos + m->nq, scratch->qpos);
  ArmQ q0{};
  for (size_t j = 0; j < 7; ++j) q0[j] = env.data()->qpos[j];
  const IkResult ik = SolveIk(m, scratch.get(), q0, targets, q0);  // within 2e-5 m per site
  env.SetArmPose(ik.q);
  return ik.error;
}

// Clip's prong tips hang on hinges the arm's joints cannot place one by one:
// its constants are checked from distances (ShapedRewardFromDistancesInBothPhases).
class RigidPlugRewardsTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RigidPlugRewardsTest, RewardsAtHandComputedPoses) {
  InsertionEnv env(GetInsertionTask(GetParam()));
  const HandValues& h = Hand(GetParam());
  const double eps = env.spec().sparse_eps;
  env.Reset(5);
  struct Pose {
    const char* what;
    double d;
    bool from_goal;
    double shaped;
    bool success;
    double ik_error = 2e-5;  // m per tip
  };
  const Pose poses[] = {
      {"at the goal", 0.0, true, 1.0, true},
      {"eps - a hair", (eps - 1e-4) / h.sites, true, h.below_eps, true},
      {"eps + a hair", (eps + 1e-4) / h.sites, true, h.above_eps, false},
      {"half-way down", h.depth / 2, true, h.half_way, false},
      {"at the opening", 0.0, false, h.opening, false},
      {"4 cm above the opening", 0.04, false, h.above_4cm, false},
      {"beyond the start", h.zero_from_h + 0.02, false, 0.0, false, 1e-3},  // far: r = 0 with 2 cm to spare
  };
  for (const Pose& p : poses) {
    ASSERT_LT(PlaceTips(env, p.d, p.from_goal), p.ik_error) << p.what;
    const InsertionEnv::Rewards r = env.ComputeRewards();
    // Each tip within 2e-5 m: c within 6e-5, r within alpha 6e-5 / c = 1.3e-3 at c = eps.
    EXPECT_NEAR(r.shaped, p.shaped, 1.5e-3) << p.what;
    EXPECT_EQ(r.success, p.success) << p.what << " (goal distance " << r.goal_distance << ")";
    EXPECT_EQ(r.sparse, p.success ? 10.0 : 0.0) << p.what;
  }
  // The start of an episode: the home pose is far above the socket, where
  // the reward is low (docs: start c ~ 0.3 - 0.6).
  env.Reset(5);
  EXPECT_LT(env.ComputeRewards().shaped, h.above_4cm);
  EXPECT_FALSE(env.ComputeRewards().success);
}

TEST_P(RigidPlugRewardsTest, TipOffsetFromGoalIsInTheSocketsFrame) {
  // Every tip 20 mm up the insertion axis from its goal and shifted 5 mm
  // along the socket's x axis and -3 mm along its y axis: the offset reads
  // (5, -3, 20) mm whatever the socket's yaw. The axes come from the socket's
  // quaternion (w x y z) by the rotation matrix's columns:
  //   x = (1 - 2(y^2 + z^2), 2(xy + wz), 2(xz - wy)), y = (2(xy - wz), 1 - 2(x^2 + z^2), 2(yz + wx)).
  InsertionEnv env(GetInsertionTask(GetParam()));
  for (uint64_t seed : {5u, 11u}) {
    env.Reset(seed);
    const auto q = env.socket_pose().quat;
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const std::array<double, 3> ex{1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)};
    const std::array<double, 3> ey{2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)};
    if (GetParam() == "drive") {
      // The bay turns by up to 0.3 rad: a yaw that a frame mix-up would show
      // (the model's own turn is pi, so x is near -world x).
      ASSERT_GT(std::abs(ex[1]), 0.03) << "seed " << seed << ": the socket barely turned";
    }
    std::array<double, 3> shift{};
    for (size_t k = 0; k < 3; ++k) shift[k] = 0.005 * ex[k] - 0.003 * ey[k];
    ASSERT_LT(PlaceTips(env, 0.02, /*from_goal=*/true, shift), 2e-5);
    const auto offset = env.TipOffsetFromGoal();
    EXPECT_NEAR(offset[0], 0.005, 5e-5) << "seed " << seed;
    EXPECT_NEAR(offset[1], -0.003, 5e-5) << "seed " << seed;
    EXPECT_NEAR(offset[2], 0.020, 5e-5) << "seed " << seed;
    // At the goal itself: nothing.
    ASSERT_LT(PlaceTips(env, 0.0, /*from_goal=*/true), 2e-5);
    for (double o : env.TipOffsetFromGoal()) EXPECT_NEAR(o, 0.0, 3e-5) << "seed " << seed;
  }
}

TEST_P(RewardsTest, PressingOnPastTheGoalReachesTheFullShapedReward) {
  // The full shaped reward (c <= eps / 2) is physically reachable: the
  // demonstrator gets to the goal, then keeps pressing down.
  InsertionEnv env(GetInsertionTask(GetParam()));
  InsertionDemonstrator demo(GetInsertionTask(GetParam()));
  int reached = 0;
  for (uint64_t seed = 0; seed < 5; ++seed) {
    auto obs = env.Reset(seed);
    demo.Reset(seed);
    bool success = false;
    double best = 0.0;
    for (int t = 0; t < 2 * env.max_steps(); ++t) {
      const StepResult r = env.Step(demo.Act(obs));
      obs = r.obs;
      success = success || r.success;
      if (success) best = std::max(best, static_cast<double>(r.shaped_reward));
    }
    ASSERT_TRUE(success) << "seed " << seed;
    reached += best == 1.0 ? 1 : 0;
  }
  EXPECT_EQ(reached, 5);
}

INSTANTIATE_TEST_SUITE_P(Tasks, RewardsTest, ::testing::Values("peg", "drive", "clip", "cable"));
INSTANTIATE_TEST_SUITE_P(Tasks, RigidPlugRewardsTest, ::testing::Values("peg", "drive", "cable"));

TEST(EpisodeEnd, TheGoalIsTerminalOnlyUnderTheSparseReward) {
  StepResult goal;
  goal.terminated = goal.success = true;
  StepResult time_up;
  time_up.truncated = true;
  StepResult both = goal;
  both.truncated = true;
  StepResult neither;
  using core::RewardKind;
  // Sparse: the goal ends the episode and nothing is bootstrapped past it.
  EXPECT_TRUE(EndOfEpisode(goal, RewardKind::kSparse).over);
  EXPECT_TRUE(EndOfEpisode(goal, RewardKind::kSparse).terminal);
  EXPECT_TRUE(EndOfEpisode(both, RewardKind::kSparse).terminal);
  // Shaped: the goal is neither an end nor terminal; evaluations stop there, not terminal.
  EXPECT_FALSE(EndOfEpisode(goal, RewardKind::kShaped).over);
  EXPECT_FALSE(EndOfEpisode(goal, RewardKind::kShaped).terminal);
  EXPECT_TRUE(EndOfEpisode(goal, RewardKind::kShaped, /*stop_at_goal=*/true).over);
  EXPECT_FALSE(EndOfEpisode(goal, RewardKind::kShaped, /*stop_at_goal=*/true).terminal);
  EXPECT_TRUE(EndOfEpisode(both, RewardKind::kShaped).over);
  EXPECT_FALSE(EndOfEpisode(both, RewardKind::kShaped).terminal);
  // The time limit ends either, and bootstraps.
  for (RewardKind k : {RewardKind::kSparse, RewardKind::kShaped}) {
    EXPECT_TRUE(EndOfEpisode(time_up, k).over);
    EXPECT_FALSE(EndOfEpisode(time_up, k).terminal);
    EXPECT_FALSE(EndOfEpisode(neither, k).over);
  }
}

TEST(EpisodeEnd, ADemonstrationUnderTheShapedRewardIsNotTerminal) {
  core::Episode e;
  e.steps.push_back({{0.0f}, {0.0f}, 0.0f, 0.4f});
  e.steps.push_back({{0.0f}, {0.0f}, 10.0f, 1.0f});
  e.terminated = true;
  core::Episode sparse = e, shaped = e;
  core::UseTrainingReward(sparse, core::RewardKind::kSparse);
  core::UseTrainingReward(shaped, core::RewardKind::kShaped);
  EXPECT_TRUE(sparse.terminated);
  EXPECT_EQ(sparse.steps[1].r, 10.0f);
  EXPECT_FALSE(shaped.terminated);
  EXPECT_EQ(shaped.steps[0].r, 0.4f);
  EXPECT_EQ(shaped.steps[1].r, 1.0f);
}

TEST(SlotRewards, ValuesAtHandComputedPoints) {
  // Above the wall: 0.5 (1 - min(1, |(x, y)| / 1.5)); inside: 0.5 + 0.5 min(1, -y / 0.2).
  EXPECT_FLOAT_EQ(SlotEnv::Shaped(0.0f, 0.0f), 0.5f);           // the gap's mouth (both phases meet)
  EXPECT_FLOAT_EQ(SlotEnv::Shaped(0.3f, 0.4f), 0.5f * (1.0f - 0.5f / 1.5f));  // |(0.3, 0.4)| = 0.5: 1/3
  EXPECT_FLOAT_EQ(SlotEnv::Shaped(1.0f, 1.0f), 0.5f * (1.0f - std::sqrt(2.0f) / 1.5f));
  EXPECT_FLOAT_EQ(SlotEnv::Shaped(0.0f, -0.1f), 0.75f);         // half-way down
  EXPECT_FLOAT_EQ(SlotEnv::Shaped(0.0f, -0.2f), 1.0f);          // the goal's edge
  EXPECT_FLOAT_EQ(SlotEnv::Shaped(0.0f, -0.25f), 1.0f);         // inside the goal
  EXPECT_LT(SlotEnv::Shaped(0.0f, -0.199f), 1.0f);              // a hair short: less
  // The goal ends the episode only under the sparse reward; an episode that
  // stays there runs to the time limit (30 steps) and is truncated there.
  SlotEnv env;
  std::vector<float> obs = env.Reset(3);
  int steps = 0;
  bool reached = false;
  StepResult r;
  do {  // over the gap first, then straight down, then keep pushing down
    const float to_gap = std::clamp(-obs[0] / SlotEnv::kStep, -1.0f, 1.0f);
    r = env.Step({to_gap, std::abs(obs[0]) < 0.01f ? -1.0f : 0.0f});
    obs = r.obs;
    ++steps;
    reached = reached || r.success;
  } while (!r.truncated);
  EXPECT_EQ(steps, SlotEnv::kMaxSteps);
  EXPECT_TRUE(reached);
  EXPECT_TRUE(r.success);  // stayed at the bottom
  EXPECT_FLOAT_EQ(r.shaped_reward, 1.0f);
  EXPECT_FALSE(EndOfEpisode(r, core::RewardKind::kShaped).terminal);
  EXPECT_TRUE(EndOfEpisode(r, core::RewardKind::kShaped).over);
}

}  // namespace
}  // namespace ddpgfd::sim
