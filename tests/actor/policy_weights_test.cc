// Weights on the wire: what the learner publishes is what the actor acts with.
#include <gtest/gtest.h>

#include <cmath>

#include "actor/policy_weights.h"
#include "actor/transition_message.h"

namespace ddpgfd::actor {
namespace {

TEST(PolicyWeights, RoundTripActsLikeTheLearnersNetwork) {
  nn::MlpSpec spec{{3, 8, 8, 2}, nn::Activation::kTanh};
  const nn::Mlp actor(spec, 5);
  const auto norm = learner::ObservationNormalizer::FromMeanInvStd({1, -2, 0.5f}, {2, 0.5f, 10});
  const auto m = ToWeightsMessage(actor, norm, 42, 1000);
  EXPECT_EQ(m.version, 42);
  EXPECT_EQ(m.num_layers, 3);
  Policy p;
  ASSERT_EQ(FromWeightsMessage(m, 3, 2, &p), "");
  EXPECT_EQ(p.version, 42);
  nn::MlpWorkspace ws, ws2;
  std::vector<float> obs{1.5f, -1.0f, 0.7f}, action;
  p.Act(obs, action, ws);
  std::vector<float> x = norm.Applied(obs);
  const nn::Matrix& direct = actor.Forward(Eigen::Map<const nn::Matrix>(x.data(), 3, 1), ws2);
  ASSERT_EQ(action.size(), 2u);
  EXPECT_FLOAT_EQ(action[0], direct(0, 0));
  EXPECT_FLOAT_EQ(action[1], direct(1, 0));
}

TEST(PolicyWeights, RefusesWhatDoesNotFit) {
  const nn::Mlp actor(nn::MlpSpec{{3, 4, 2}, nn::Activation::kTanh}, 1);
  const auto good = ToWeightsMessage(actor, learner::ObservationNormalizer::Identity(3), 1, 0);
  Policy p;
  EXPECT_NE(FromWeightsMessage(good, 4, 2, &p), "");  // another task's sizes
  auto nan = good;
  nan.values[3] = NAN;
  EXPECT_NE(FromWeightsMessage(nan, 3, 2, &p), "");
  auto short_values = good;
  short_values.values.pop_back();
  short_values.num_values--;
  EXPECT_NE(FromWeightsMessage(short_values, 3, 2, &p), "");
  auto bad_scale = good;
  bad_scale.obs_inv_std[0] = 0.0f;
  EXPECT_NE(FromWeightsMessage(bad_scale, 3, 2, &p), "");
  auto bad_act = good;
  bad_act.layer_activation[0] = 9;
  EXPECT_NE(FromWeightsMessage(bad_act, 3, 2, &p), "");
  EXPECT_EQ(p.version, -1);  // untouched by every refusal
}

TEST(TransitionMessage, ChecksSizesAndValues) {
  replay::Transition t;
  t.s = t.s_next = t.s_n = {1, 2};
  t.a = {0.5f};
  t.n = 3;
  t.gamma_n = 0.7f;
  t.n_step_return = 1.5f;
  auto m = TransitionToMessage(t, 0.25f);
  EXPECT_EQ(m.shaped_r, 0.25f);
  replay::Transition back;
  ASSERT_EQ(TransitionFromMessage(m, 2, 1, &back), "");
  EXPECT_EQ(back.s, t.s);
  EXPECT_EQ(back.n, 3);
  EXPECT_EQ(back.gamma_n, 0.7f);
  EXPECT_NE(TransitionFromMessage(m, 3, 1, &back), "");
  auto nan = m;
  nan.s_n[1] = INFINITY;
  EXPECT_NE(TransitionFromMessage(nan, 2, 1, &back), "");
  auto bad_gamma = m;
  bad_gamma.gamma_n = 1.5f;
  EXPECT_NE(TransitionFromMessage(bad_gamma, 2, 1, &back), "");
}

}  // namespace
}  // namespace ddpgfd::actor
