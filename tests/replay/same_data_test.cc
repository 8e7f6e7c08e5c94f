// One transition, end to end: the in-process trainer's path (transitions
// built and stored in one process) and the stack's path (an episode batch on
// the wire, validated by the replay server, sampled into a response on the
// wire, turned back into a minibatch by the learner) store and sample the
// same data. Same episodes, same sampler seed: identical minibatches.
#include <gtest/gtest.h>

#include <random>

#include "core/nstep.h"
#include "core/observation_normalizer.h"
#include "msgs/episode_message.h"
#include "msgs/sample_message.h"
#include "msgs/transition_message.h"
#include "replay_server/prioritized_replay.h"

namespace ddpgfd {
namespace {

constexpr int kObs = 3, kAct = 2, kN = 4;
constexpr float kGamma = 0.9f;

std::vector<core::Episode> MakeEpisodes() {
  std::mt19937_64 rng(11);
  std::normal_distribution<float> x(0.0f, 2.0f);
  std::vector<core::Episode> episodes;
  for (int e = 0; e < 6; ++e) {
    core::Episode ep;
    const int steps = 3 + 2 * e;
    for (int t = 0; t < steps; ++t) {
      ep.steps.push_back({{x(rng), x(rng), x(rng)}, {x(rng) * 0.1f, x(rng) * 0.1f}, t == steps - 1 ? 10.0f : 0.0f,
                          0.1f * static_cast<float>(t)});
    }
    ep.final_obs = {x(rng), x(rng), x(rng)};
    ep.terminated = e % 2 == 0;
    episodes.push_back(ep);
  }
  return episodes;
}

// GCC 12 reports lcm-gen's decode (inlined here) as reading msg_hash
// uninitialised; it is read from the buffer first. A false positive.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
template <typename T>
T OverTheWire(const T& message) {
  std::vector<uint8_t> bytes(static_cast<size_t>(message.getEncodedSize()));
  EXPECT_EQ(message.encode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
  T back;
  EXPECT_EQ(back.decode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
  return back;
}
#pragma GCC diagnostic pop

TEST(SameData, InProcessAndStackSampleIdenticalMinibatches) {
  const auto episodes = MakeEpisodes();
  const auto normalizer = core::ObservationNormalizer::FromMeanInvStd({0.5f, -1, 2}, {0.5f, 2, 1}).value();
  replay::ReplayConfig rc;
  rc.obs_dim = kObs;
  rc.act_dim = kAct;
  rc.capacity = 1000;
  rc.demo_capacity = 1;
  replay::PrioritizedReplay in_process(rc), stack(rc);
  int64_t version = 100;
  for (const auto& episode : episodes) {
    // In process: the trainer builds the transitions and stores them.
    for (const auto& t : core::BuildTransitions(episode, kN, kGamma, false, version)) in_process.Add(t);
    // Stack: the actor's episode batch, over the wire, checked as the replay server checks it.
    const auto batch = OverTheWire(msgs::EpisodeToBatch(episode, kN, kGamma, false, version, 0, version));
    std::vector<core::Transition> received;
    ASSERT_TRUE(msgs::TransitionsFromBatch(batch, kObs, kAct, &received).ok());
    for (const auto& t : received) stack.Add(t);
    ++version;
  }
  ASSERT_EQ(in_process.size(), stack.size());

  std::mt19937_64 rng_a(5), rng_b(5);
  core::SampledBatch a, sampled, b;
  core::Transition scratch;
  for (int round = 0; round < 3; ++round) {
    ASSERT_TRUE(in_process.Sample(16, 1.0, rng_a, a));
    normalizer.ApplyToBatch(a.batch);  // the trainer normalises what it samples
    ASSERT_TRUE(stack.Sample(16, 1.0, rng_b, sampled));
    ddpgfd_msgs::sample_response_t response{};
    msgs::AppendSampleItems(sampled, response, scratch);
    response.num_items = static_cast<int32_t>(response.items.size());
    ASSERT_TRUE(msgs::SampleItemsToBatch(OverTheWire(response), 0, 16, kObs, kAct, &b, scratch).ok());
    normalizer.ApplyToBatch(b.batch);  // so does the learner service

    EXPECT_EQ(a.keys, b.keys);
    EXPECT_EQ(a.probabilities, b.probabilities);
    EXPECT_EQ(a.batch.s, b.batch.s);
    EXPECT_EQ(a.batch.s_next, b.batch.s_next);
    EXPECT_EQ(a.batch.s_n, b.batch.s_n);
    EXPECT_EQ(a.batch.a, b.batch.a);
    EXPECT_EQ(a.batch.r, b.batch.r);
    EXPECT_EQ(a.batch.n_step_return, b.batch.n_step_return);
    EXPECT_EQ(a.batch.gamma_n, b.batch.gamma_n);
    EXPECT_EQ(a.batch.done, b.batch.done);
    EXPECT_EQ(a.batch.n_step_done, b.batch.n_step_done);
    EXPECT_EQ(a.batch.weight, b.batch.weight);
    EXPECT_EQ(a.batch.n, b.batch.n);
    EXPECT_EQ(a.batch.policy_version, b.batch.policy_version);
    // Sampled items carry their true n, gamma^n and version: no placeholders.
    for (int i = 0; i < 16; ++i) {
      const auto ui = static_cast<size_t>(i);
      EXPECT_GE(b.batch.n[ui], 1);
      EXPECT_LE(b.batch.n[ui], kN);
      EXPECT_EQ(b.batch.n_step[ui], kN);
      EXPECT_FLOAT_EQ(b.batch.gamma[i], kGamma);
      EXPECT_NEAR(b.batch.gamma_n[i], std::pow(kGamma, static_cast<float>(b.batch.n[ui])), 1e-6f);
      EXPECT_GE(b.batch.policy_version[ui], 100);
      EXPECT_LT(b.batch.policy_version[ui], 106);
    }
  }
}

}  // namespace
}  // namespace ddpgfd
