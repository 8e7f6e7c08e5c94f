// One transition on the wire: every field survives the round trip, and what
// does not make a sound target is refused with a reason.
#include <gtest/gtest.h>

#include <cmath>

#include "msgs/episode_message.h"
#include "msgs/transition_message.h"

namespace ddpgfd::msgs {
namespace {

core::Transition MakeTransition() {
  core::Transition t;
  t.s = {1, 2};
  t.s_next = {3, 4};
  t.s_n = {5, 6};
  t.a = {0.5f};
  t.r = 10.0f;
  t.done = true;
  t.n = 3;
  t.n_step = 5;
  t.gamma = 0.9f;
  t.gamma_n = 0.729f;  // 0.9^3, by hand
  t.n_step_return = 1.5f;
  t.n_step_done = true;
  t.is_demo = true;
  t.policy_version = 123456789012LL;
  t.episode_step = 41;
  return t;
}

TEST(TransitionMessage, EveryFieldRoundTrips) {
  const core::Transition t = MakeTransition();
  const auto m = TransitionToMessage(t, 0.25f);
  EXPECT_EQ(m.shaped_r, 0.25f);
  EXPECT_EQ(m.obs_dim, 2);
  EXPECT_EQ(m.act_dim, 1);
  core::Transition back;
  ASSERT_TRUE(TransitionFromMessage(m, 2, 1, &back).ok());
  EXPECT_EQ(back.s, t.s);
  EXPECT_EQ(back.s_next, t.s_next);
  EXPECT_EQ(back.s_n, t.s_n);
  EXPECT_EQ(back.a, t.a);
  EXPECT_EQ(back.r, 10.0f);
  EXPECT_TRUE(back.done);
  EXPECT_EQ(back.n, 3);
  EXPECT_EQ(back.n_step, 5);
  EXPECT_FLOAT_EQ(back.gamma, 0.9f);
  EXPECT_FLOAT_EQ(back.gamma_n, 0.729f);
  EXPECT_FLOAT_EQ(back.n_step_return, 1.5f);
  EXPECT_TRUE(back.n_step_done);
  EXPECT_TRUE(back.is_demo);
  EXPECT_EQ(back.policy_version, 123456789012LL);
  EXPECT_EQ(back.episode_step, 41);
}

TEST(TransitionMessage, RefusesWhatCannotBeATarget) {
  const auto m = TransitionToMessage(MakeTransition(), 0.0f);
  core::Transition back;
  EXPECT_FALSE(TransitionFromMessage(m, 3, 1, &back).ok());  // another task's sizes
  auto nan = m;
  nan.s_n[1] = INFINITY;
  EXPECT_FALSE(TransitionFromMessage(nan, 2, 1, &back).ok());
  auto gamma_n_not_power = m;
  gamma_n_not_power.gamma_n = 0.81f;  // 0.9^2 with n = 3
  const Status s = TransitionFromMessage(gamma_n_not_power, 2, 1, &back);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("gamma_n"), std::string::npos) << s.message();
  auto n_above_horizon = m;
  n_above_horizon.n = 6;  // n_step is 5
  EXPECT_FALSE(TransitionFromMessage(n_above_horizon, 2, 1, &back).ok());
  auto bad_gamma = m;
  bad_gamma.gamma = 1.5f;
  EXPECT_FALSE(TransitionFromMessage(bad_gamma, 2, 1, &back).ok());
}

TEST(TransitionMessage, BatchErrorsNameTheTransition) {
  core::Episode e;
  for (int t = 0; t < 4; ++t) e.steps.push_back({{static_cast<float>(t), 0}, {0.1f}, 0.0f, 0.0f});
  e.final_obs = {4, 0};
  auto batch = EpisodeToBatch(e, 2, 0.5f, false, 3, 1, 0);
  std::vector<core::Transition> out;
  ASSERT_TRUE(TransitionsFromBatch(batch, 2, 1, &out).ok());
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[3].n, 1);  // the window is cut at the episode end
  EXPECT_FLOAT_EQ(out[0].gamma_n, 0.25f);
  batch.transitions[2].s[0] = NAN;
  const Status s = TransitionsFromBatch(batch, 2, 1, &out);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind("transition 2: ", 0), 0u) << s.message();
}

}  // namespace
}  // namespace ddpgfd::msgs
