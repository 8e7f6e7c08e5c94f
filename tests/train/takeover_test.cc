// When the demonstrator takes over: in a share p of the episodes, at a step
// uniform over [0, max_steps), and from there to the episode's end.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tools/train/takeover.h"

namespace ddpgfd::train {
namespace {

constexpr int kMaxSteps = 30;

// The step the demonstrator takes over at in the episode just started, or -1.
int TakeoverStep(Takeover& takeover) {
  int at = -1;
  for (int t = 0; t < kMaxSteps; ++t) {
    const bool acts = takeover.Acts(t);
    if (acts && at < 0) {
      EXPECT_TRUE(takeover.just_began()) << t;
      at = t;
    } else {
      EXPECT_FALSE(takeover.just_began()) << t;
    }
    EXPECT_EQ(acts, at >= 0) << "once taken over, the demonstrator acts to the end (step " << t << ")";
  }
  return at;
}

TEST(Takeover, NeverAtProbabilityZero) {
  Takeover takeover("slot", 0.0, 1);
  for (int e = 0; e < 100; ++e) {
    takeover.StartEpisode(kMaxSteps);
    EXPECT_EQ(TakeoverStep(takeover), -1);
  }
  EXPECT_EQ(takeover.counts().takeovers, 0);
}

TEST(Takeover, AShareOfTheEpisodesAtAUniformStep) {
  constexpr int kEpisodes = 60000;
  constexpr double kP = 0.25;
  Takeover takeover("slot", kP, 7);
  std::vector<int> at_step(kMaxSteps, 0);
  int taken = 0;
  for (int e = 0; e < kEpisodes; ++e) {
    takeover.StartEpisode(kMaxSteps);
    if (const int at = TakeoverStep(takeover); at >= 0) {
      ++taken;
      ++at_step[static_cast<size_t>(at)];
    }
  }
  EXPECT_EQ(takeover.counts().takeovers, taken);
  // Binomial(60000, 0.25): mean 15000, sigma 106; 5 sigma.
  EXPECT_NEAR(taken, kEpisodes * kP, 5 * std::sqrt(kEpisodes * kP * (1 - kP)));
  // Each of the 30 steps 1/30 of the takeovers: ~500, sigma ~22; 5 sigma,
  // and a chi-square over the 30 cells below its 99.9th percentile (29 dof: 58.3).
  double chi2 = 0;
  const double expected = static_cast<double>(taken) / kMaxSteps;
  for (int t = 0; t < kMaxSteps; ++t) {
    EXPECT_NEAR(at_step[static_cast<size_t>(t)], expected, 5 * std::sqrt(expected)) << "step " << t;
    chi2 += std::pow(at_step[static_cast<size_t>(t)] - expected, 2) / expected;
  }
  EXPECT_LT(chi2, 58.3);
}

TEST(Takeover, ItsPartEndsAtTheGoalOrAfterMaxStepsOfItsOwn) {
  Takeover takeover("slot", 1.0, 3);
  takeover.StartEpisode(kMaxSteps);
  int t = 0;
  while (!takeover.Acts(t)) ++t;
  const std::vector<float> obs{0.3f, 0.5f};
  for (int k = 1; k <= kMaxSteps; ++k) {
    EXPECT_EQ(takeover.Act(obs).size(), 2u);
    EXPECT_TRUE(takeover.PartOver(true)) << "the goal ends it at any step";
    EXPECT_EQ(takeover.PartOver(false), k == kMaxSteps) << k;
  }
  EXPECT_EQ(takeover.counts().steps, kMaxSteps);
  takeover.PartStored(true, 12);
  takeover.PartStored(false, 30);
  EXPECT_EQ(takeover.counts().successes, 1);
  EXPECT_EQ(takeover.counts().demo_steps, 12);
}

}  // namespace
}  // namespace ddpgfd::train
