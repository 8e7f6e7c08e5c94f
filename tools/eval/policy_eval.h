#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

#include "core/reward_kind.h"

namespace ddpgfd::eval {

// `ddpgfd eval`: a policy file's noise-free episodes in simulation.
struct EvalOptions {
  std::string policy;  // a policy.nn of ddpgfd train (networks "normalizer" and "actor")
  std::string task = "peg";
  int32_t episodes = 20;
  // The episodes are those of `ddpgfd train --seed S`'s final evaluation
  // (train::FinalEvaluationSeed), so eval --seed S --episodes 50 --reward R
  // repeats a run's summary.json on its policy.nn.
  int64_t seed = 1;
  core::RewardKind reward = core::RewardKind::kSparse;  // of mean_return
  // Not empty: a CSV with one row per episode -- how it ended and, on the
  // insertion tasks, where the plug ended against the goal in the socket's
  // frame (InsertionEnv::TipOffsetFromGoal), in mm.
  std::string episodes_csv;
  // Not empty: a CSV with one row per step of every episode -- the action,
  // the shaped reward, the tip-to-goal offset and the plug's own joints
  // (InsertionEnv::PlugJointPositions), and Q(s, a) and dQ/da from the
  // file's critic when it holds one: how a policy moves where it fails.
  std::string trace;

  void Validate() const;  // throws StartupError naming the option
};

struct EvalResult {
  int32_t episodes = 0;
  int32_t successes = 0;
  double success_rate = 0;
  double mean_success_steps = 0;  // control steps of the successful episodes (0: none)
  double mean_shaped = 0;         // shaped reward at each episode's end, in [0, 1]
  double mean_return = 0;         // of options.reward
  uint64_t first_episode_seed = 0;
};

// Runs the episodes with the project's evaluation loop (train::Evaluate, the
// trainers' own). Throws StartupError naming the cause: an unknown task, a
// policy file that is missing, unreadable or made for other sizes, an
// episodes CSV or a trace that cannot be written.
EvalResult EvaluatePolicy(const EvalOptions& options);

// One line for people, and the same as JSON (--json).
std::string FormatEvalResult(const EvalOptions& options, const EvalResult& result);
nlohmann::json EvalResultJson(const EvalOptions& options, const EvalResult& result);

}  // namespace ddpgfd::eval
