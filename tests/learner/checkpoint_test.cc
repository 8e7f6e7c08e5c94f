// Learner checkpoints: what a restarted learner reads back is what was saved,
// every critic of the ensemble included; a file without a critic this learner
// has is refused with the network's name.
#include "learner/checkpoint.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "common/error.h"

namespace ddpgfd::learner {
namespace {

DdpgfdConfig SmallConfig(int critics) {
  DdpgfdConfig c;
  c.obs_dim = 3;
  c.act_dim = 2;
  c.actor_hidden = c.critic_hidden = {8};
  c.critics = critics;
  c.seed = 11;
  return c;
}

core::TransitionBatch SmallBatch() {
  core::TransitionBatch b;
  b.Resize(3, 2, 4);
  for (int i = 0; i < 4; ++i) {
    const auto x = static_cast<float>(i);
    b.s.col(i) << x, -x, 0.5f * x;
    b.s_next.col(i) << x + 1, -x, 0.5f * x;
    b.s_n.col(i) << x + 2, -x, 0.5f * x;
    b.a.col(i) << 0.1f * x, -0.2f * x;
    b.r[i] = i == 3 ? 10.0f : 0.0f;
    b.done[i] = i == 3 ? 1.0f : 0.0f;
    b.n_step_return[i] = b.r[i];
    b.gamma_n[i] = 0.5f;
    b.n_step_done[i] = b.done[i];
    b.is_demo[i] = i % 2 == 0 ? 1.0f : 0.0f;
    b.weight[i] = 1.0f;
  }
  return b;
}

std::string FreshDir(const std::string& name) {
  std::string dir = ::testing::TempDir() + "/checkpoint_test_" + name;
  std::filesystem::remove_all(dir);
  return dir;
}

TEST(Checkpoint, BothCriticsTheirTargetsAndOptimisersComeBack) {
  DdpgfdLearner trained(SmallConfig(2));
  for (int u = 0; u < 5; ++u) trained.Update(SmallBatch(), nullptr);  // N' = 100: targets still the initial ones
  const std::string dir = FreshDir("two");
  SaveCheckpoint(dir, trained, core::ObservationNormalizer::Identity(3), {5, 2, true});

  DdpgfdConfig other = SmallConfig(2);
  other.seed = 12;  // other initial weights: everything must come from the file
  DdpgfdLearner restored(other);
  core::ObservationNormalizer norm;
  const auto counters = LoadCheckpoint(dir, restored, norm);
  ASSERT_TRUE(counters.has_value());
  EXPECT_EQ(counters->updates, 5);
  EXPECT_EQ(restored.updates(), 5);
  EXPECT_EQ(restored.actor().params(), trained.actor().params());
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(restored.critic(k).params(), trained.critic(k).params()) << k;
    EXPECT_EQ(restored.target_critic(k).params(), trained.target_critic(k).params()) << k;
    EXPECT_EQ(restored.mutable_critic_optimizer(k).m(), trained.mutable_critic_optimizer(k).m()) << k;
    EXPECT_EQ(restored.critic_optimizer(k).steps(), 5) << k;
  }
  EXPECT_NE(restored.critic(0).params(), restored.critic(1).params());
  // The restored learner goes on exactly as the saved one does.
  trained.Update(SmallBatch(), nullptr);
  restored.Update(SmallBatch(), nullptr);
  EXPECT_EQ(restored.critic(1).params(), trained.critic(1).params());
  EXPECT_EQ(restored.actor().params(), trained.actor().params());
}

TEST(Checkpoint, AOneCriticFileIntoATwoCriticLearnerNamesTheMissingCritic) {
  DdpgfdLearner one(SmallConfig(1));
  const std::string dir = FreshDir("one");
  SaveCheckpoint(dir, one, core::ObservationNormalizer::Identity(3), {0, -1, false});
  DdpgfdLearner two(SmallConfig(2));
  core::ObservationNormalizer norm;
  try {
    LoadCheckpoint(dir, two, norm);
    FAIL() << "a checkpoint without critic2 loaded into a two-critic learner";
  } catch (const StartupError& e) {
    EXPECT_NE(std::string(e.what()).find("no network 'critic2'"), std::string::npos) << e.what();
  }
  // And the one-critic learner reads its own file (no critic2 asked for).
  DdpgfdLearner again(SmallConfig(1));
  EXPECT_TRUE(LoadCheckpoint(dir, again, norm).has_value());
  EXPECT_EQ(again.critic().params(), one.critic().params());
}

}  // namespace
}  // namespace ddpgfd::learner
