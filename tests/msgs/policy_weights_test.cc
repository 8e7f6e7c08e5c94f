// Weights on the wire: what the learner publishes is what the actor acts with.
#include <gtest/gtest.h>

#include <cmath>

#include "msgs/policy_weights.h"

namespace ddpgfd::msgs {
namespace {

TEST(PolicyWeights, RoundTripActsLikeTheLearnersNetwork) {
  nn::MlpSpec spec{{3, 8, 8, 2}, nn::Activation::kTanh};
  const nn::Mlp actor(spec, 5);
  const auto norm = core::ObservationNormalizer::FromMeanInvStd({1, -2, 0.5f}, {2, 0.5f, 10}).value();
  const auto m = ToWeightsMessage(actor, norm, 42, 1000);
  EXPECT_EQ(m.version, 42);
  EXPECT_EQ(m.num_layers, 3);
  core::Policy p;
  ASSERT_TRUE(FromWeightsMessage(m, 3, 2, &p).ok());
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
  const auto good = ToWeightsMessage(actor, core::ObservationNormalizer::Identity(3), 1, 0);
  core::Policy p;
  EXPECT_FALSE(FromWeightsMessage(good, 4, 2, &p).ok());  // another task's sizes
  auto nan = good;
  nan.values[3] = NAN;
  EXPECT_FALSE(FromWeightsMessage(nan, 3, 2, &p).ok());
  auto short_values = good;
  short_values.values.pop_back();
  short_values.num_values--;
  EXPECT_FALSE(FromWeightsMessage(short_values, 3, 2, &p).ok());
  auto bad_scale = good;
  bad_scale.obs_inv_std[0] = 0.0f;
  EXPECT_FALSE(FromWeightsMessage(bad_scale, 3, 2, &p).ok());
  auto bad_act = good;
  bad_act.layer_activation[0] = 9;
  EXPECT_FALSE(FromWeightsMessage(bad_act, 3, 2, &p).ok());
  EXPECT_EQ(p.version, -1);  // untouched by every refusal
}

}  // namespace
}  // namespace ddpgfd::msgs
