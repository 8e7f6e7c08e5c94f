// Per-task defaults: `ddpgfd train --task peg` alone trains with peg's measured
// settings, and whatever the user passes -- a flag or a config file, even at
// the in-class value -- wins.
#include "tools/train/task_defaults.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "tools/train/train_config.h"

namespace ddpgfd::train {
namespace {

struct Parsed {
  TrainConfig config;
  std::vector<std::string> applied;
};

Parsed ParseTrain(std::vector<std::string> args) {
  Parsed p;
  ConfigRegistry registry;
  RegisterTrainConfig(registry, p.config);
  args.insert(args.begin(), "train");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  CLI::App app{"train"};
  EXPECT_EQ(ParseCommandLine(app, registry, static_cast<int>(argv.size()), argv.data()), std::nullopt);
  p.applied = ApplyTaskDefaults(registry, p.config.task);
  return p;
}

TEST(TaskDefaults, EveryTrainerDefaultsToThePapersFortyUpdatesPerStep) {
  EXPECT_EQ(TrainConfig{}.updates_per_step, 40);
  EXPECT_EQ(ParseTrain({"--task", "peg"}).config.updates_per_step, 40);
}

TEST(TaskDefaults, PegAloneGetsPegsMeasuredSettings) {
  const Parsed p = ParseTrain({"--task", "peg"});
  EXPECT_FLOAT_EQ(p.config.learner.gamma, 0.9f);
  EXPECT_FLOAT_EQ(p.config.learner.eps_demo, 1.0f);
  EXPECT_TRUE(p.config.learner.critic_layer_norm);
  EXPECT_EQ(p.config.env_steps, 40000);
  EXPECT_EQ(p.config.eval_every, 2500);
  // The decaying behaviour-cloning term: 10,000 at the start, 5,000 after 100,000 updates, no Q filter.
  EXPECT_FLOAT_EQ(p.config.learner.bc_weight, 10000.0f);
  EXPECT_DOUBLE_EQ(p.config.learner.bc_halflife, 100000.0);
  EXPECT_FALSE(p.config.learner.q_filter);
  EXPECT_EQ(p.applied, (std::vector<std::string>{"learner.gamma = 0.9", "learner.eps_demo = 1", "learner.critic_layer_norm = true",
                                                 "env-steps = 40000", "eval-every = 2500", "learner.bc_weight = 10000",
                                                 "learner.bc_halflife = 100000", "learner.q_filter = false"}));
}

TEST(TaskDefaults, DriveClipAndCableKeepThePapersDdpgfdWithoutBehaviourCloning) {
  const TrainConfig in_class;
  for (const char* task : {"drive", "clip", "cable"}) {
    const Parsed p = ParseTrain({"--task", task});
    EXPECT_FLOAT_EQ(p.config.learner.bc_weight, 0.0f) << task;
    EXPECT_EQ(p.config.learner.q_filter, in_class.learner.q_filter) << task;
    EXPECT_EQ(p.config.env_steps, 100000) << task;
    EXPECT_TRUE(p.config.learner.critic_layer_norm) << task;
  }
}

TEST(TaskDefaults, PinningBehaviourCloningOffOnPegKeepsTheRestOfPegsSettings) {
  // What bench/run paper passes to measure the paper's DDPGfD on peg.
  const Parsed p = ParseTrain({"--task", "peg", "--learner.bc_weight", "0", "--env-steps", "100000"});
  EXPECT_FLOAT_EQ(p.config.learner.bc_weight, 0.0f);
  EXPECT_EQ(p.config.env_steps, 100000);
  EXPECT_FLOAT_EQ(p.config.learner.gamma, 0.9f);
  EXPECT_EQ(std::count(p.applied.begin(), p.applied.end(), "learner.bc_weight = 10000"), 0);
}

TEST(TaskDefaults, WhatTheUserPassesWins) {
  const TrainConfig in_class;
  // Flags, one of them at the in-class value (layer norm off is the in-class default).
  const Parsed p = ParseTrain({"--task", "drive", "--learner.gamma", "0.95", "--learner.critic_layer_norm", "false",
                               "--env-steps", "1234"});
  EXPECT_FLOAT_EQ(p.config.learner.gamma, 0.95f);
  EXPECT_FALSE(p.config.learner.critic_layer_norm);
  EXPECT_EQ(p.config.env_steps, 1234);
  EXPECT_FLOAT_EQ(p.config.learner.eps_demo, 1.0f);  // not passed: the task's
  EXPECT_EQ(p.applied, (std::vector<std::string>{"learner.eps_demo = 1", "eval-every = 2500"}));
  // A config file counts as the user's too.
  const std::string path = ::testing::TempDir() + "/task_defaults_test.toml";
  std::ofstream(path) << "[learner]\neps_demo = " << in_class.learner.eps_demo << "\n";
  const Parsed f = ParseTrain({"--task", "cable", "--config", path});
  EXPECT_FLOAT_EQ(f.config.learner.eps_demo, in_class.learner.eps_demo);
  EXPECT_FLOAT_EQ(f.config.learner.gamma, 0.9f);
}

TEST(TaskDefaults, SlotKeepsTheInClassDefaults) {
  const TrainConfig in_class;
  const Parsed p = ParseTrain({"--task", "slot"});
  EXPECT_TRUE(p.applied.empty());
  EXPECT_FLOAT_EQ(p.config.learner.gamma, in_class.learner.gamma);
  EXPECT_EQ(p.config.env_steps, in_class.env_steps);
}

TEST(TaskDefaults, EveryTaskDefaultNamesARealKeyOfTheRightType) {
  for (const char* task : {"slot", "peg", "drive", "clip", "cable"}) {
    TrainConfig c;
    ConfigRegistry registry;
    RegisterTrainConfig(registry, c);
    EXPECT_NO_THROW(ApplyTaskDefaults(registry, task)) << task;
    EXPECT_NO_THROW(c.Validate()) << task;
  }
}

}  // namespace
}  // namespace ddpgfd::train
