#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/config/config_registry.h"
#include "core/reward_kind.h"
#include "learner/ddpgfd_update.h"
#include "replay_server/prioritized_replay.h"

namespace ddpgfd::train {

// `ddpgfd train` settings. Defaults: the built-in slot task learned under a
// minute on this machine (docs/RESULTS.md).
// What `ddpgfd train` runs: DDPGfD (DDPG when there are no demonstrations)
// or the behaviour-cloning baseline.
enum class Algo { kDdpgfd, kBc };
const std::vector<std::pair<std::string_view, Algo>>& AlgoNames();
inline std::string_view Name(Algo algo) { return algo == Algo::kBc ? "bc" : "ddpgfd"; }

struct TrainConfig {
  std::string task = "slot";
  core::RewardKind reward = core::RewardKind::kSparse;  // the reward that trains
  Algo algo = Algo::kDdpgfd;
  // Demonstrations loaded before training: a number N (the scripted
  // demonstrator records N successful episodes now) or a demonstration log
  // written by `ddpgfd demos`; "0" for none (plain DDPG).
  std::string demos = "10";
  int64_t seed = 1;
  int32_t threads = 1;              // Eigen threads of the network products
  int64_t env_steps = 3000;
  int32_t updates_per_step = 40;    // learning updates per environment step (the paper's 40)
  int32_t batch = 64;
  std::vector<int32_t> hidden{64, 64};  // hidden layer widths of actor and critic
  int32_t n_step = 10;
  double noise = 0.3;               // std of the Gaussian action noise
  double noise_correlation = 0.0;   // its step-to-step correlation rho (core/action_noise.h); 0: white, the paper's
  int32_t pretrain_updates = 500;   // demonstration-only updates before acting
  bool pretrain_critic_only = false; // pre-training steps the critic only (the actor starts untrained)
  // Not the paper's: the share of training episodes the scripted demonstrator
  // takes over at a random step (tools/train/takeover.h); 0: none, the paper's.
  double takeover = 0.0;
  double beta = 1.0;                // importance-sampling exponent
  int64_t eval_every = 250;         // env steps between curve points
  int32_t eval_episodes = 20;
  int32_t final_eval_episodes = 50;
  std::string out;                  // output directory ("" = write nothing)
  learner::DdpgfdConfig learner;
  replay::ReplayConfig replay;
  // Not a key: the task's defaults applied because the user did not set those
  // keys ("key = value"; tools/train/task_defaults.h), for summary.json.
  std::vector<std::string> task_defaults;

  void Validate() const;  // throws StartupError naming the field
  // N when `demos` is a number, -1 when it names a log file.
  int DemoCount() const;
  bool HasDemos() const { return DemoCount() != 0; }
};

// Declares the fields for flags and TOML: top-level keys are the flags of
// `ddpgfd train` (env-steps = 3000 / --env-steps 3000), plus [learner] and [replay].
void RegisterTrainConfig(ConfigRegistry& registry, TrainConfig& config);

}  // namespace ddpgfd::train
