// n-step transitions: returns cut at the episode end; termination and
// truncation treated differently.
#include "core/nstep.h"

#include <gtest/gtest.h>

namespace ddpgfd::core {
namespace {

Episode MakeEpisode(int steps, bool terminated) {
  Episode e;
  for (int t = 0; t < steps; ++t) e.steps.push_back({{static_cast<float>(t)}, {0.5f}, static_cast<float>(t + 1)});
  e.final_obs = {static_cast<float>(steps)};
  e.terminated = terminated;
  return e;
}

TEST(NStep, TerminatedEpisode) {
  const float g = 0.5f;
  const auto tr = BuildTransitions(MakeEpisode(5, true), 3, g, false, 7);  // rewards 1..5
  ASSERT_EQ(tr.size(), 5u);
  // t = 0: full window: 1 + 0.5*2 + 0.25*3, bootstrap from s_3 with gamma^3
  EXPECT_FLOAT_EQ(tr[0].n_step_return, 1 + 0.5f * 2 + 0.25f * 3);
  EXPECT_EQ(tr[0].n, 3);
  EXPECT_FLOAT_EQ(tr[0].gamma_n, 0.125f);
  // Every transition carries the n and gamma it was built with, and its version.
  for (const auto& t : tr) {
    EXPECT_EQ(t.n_step, 3);
    EXPECT_FLOAT_EQ(t.gamma, 0.5f);
    EXPECT_EQ(t.policy_version, 7);
  }
  EXPECT_FLOAT_EQ(tr[0].s_n[0], 3.0f);
  EXPECT_FALSE(tr[0].n_step_done);
  EXPECT_FALSE(tr[0].done);
  EXPECT_FLOAT_EQ(tr[0].s_next[0], 1.0f);
  // t = 2: window reaches the terminal step exactly: no bootstrap
  EXPECT_FLOAT_EQ(tr[2].n_step_return, 3 + 0.5f * 4 + 0.25f * 5);
  EXPECT_TRUE(tr[2].n_step_done);
  // t = 3: cut at the end: 2 rewards
  EXPECT_EQ(tr[3].n, 2);
  EXPECT_FLOAT_EQ(tr[3].n_step_return, 4 + 0.5f * 5);
  EXPECT_FLOAT_EQ(tr[3].gamma_n, 0.25f);
  EXPECT_TRUE(tr[3].n_step_done);
  EXPECT_FLOAT_EQ(tr[3].s_n[0], 5.0f);  // the final state
  // t = 4: the last step is terminal in both returns
  EXPECT_TRUE(tr[4].done);
  EXPECT_TRUE(tr[4].n_step_done);
  EXPECT_EQ(tr[4].n, 1);
  EXPECT_FLOAT_EQ(tr[4].s_next[0], 5.0f);
  EXPECT_EQ(tr[4].policy_version, 7);
  EXPECT_EQ(tr[4].episode_step, 4);
}

TEST(NStep, TruncatedEpisodeAlwaysBootstraps) {
  const auto tr = BuildTransitions(MakeEpisode(4, false), 3, 0.9f, true, -1);
  for (const auto& t : tr) {
    EXPECT_FALSE(t.done);
    EXPECT_FALSE(t.n_step_done);
    EXPECT_TRUE(t.is_demo);
  }
  EXPECT_EQ(tr[2].n, 2);  // cut by the time limit, bootstraps from the last state
  EXPECT_FLOAT_EQ(tr[2].gamma_n, 0.81f);
  EXPECT_FLOAT_EQ(tr[2].s_n[0], 4.0f);
  EXPECT_FLOAT_EQ(tr[3].n_step_return, 4.0f);
}

TEST(NStep, OneStepIsPlainTd) {
  const auto tr = BuildTransitions(MakeEpisode(3, true), 1, 0.9f, false, 0);
  for (size_t t = 0; t < 3; ++t) {
    EXPECT_FLOAT_EQ(tr[t].n_step_return, tr[t].r);
    EXPECT_FLOAT_EQ(tr[t].gamma_n, 0.9f);
    EXPECT_EQ(tr[t].s_n, tr[t].s_next);
    EXPECT_EQ(tr[t].n_step_done, tr[t].done);
  }
  EXPECT_THROW(BuildTransitions(MakeEpisode(3, true), 0, 0.9f, false, 0), std::invalid_argument);
}

}  // namespace
}  // namespace ddpgfd::core
