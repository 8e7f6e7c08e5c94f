#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <vector>

#include "sim/environment.h"
#include "tools/train/in_process_trainer.h"

namespace ddpgfd::train {

// What both trainers share: evaluation and the run's output files.

// The reward a run trains on, of one step.
float TrainingReward(const TrainConfig& c, const sim::StepResult& r);

// pi(s) of a raw observation (the policy normalises it itself).
using ActFn = std::function<void(const std::vector<float>& obs, std::vector<float>& action)>;

// Seeds of the curve's evaluation episodes and of the final evaluation: the
// same for every method of a run seed, apart from the training episodes'.
uint64_t EvaluationSeed(int64_t run_seed);
uint64_t FinalEvaluationSeed(int64_t run_seed);

// How one evaluation episode ended; `env` still holds its last state.
struct EpisodeEnd {
  int episode = 0;  // 0, 1, ... within the evaluation
  uint64_t seed = 0;
  int steps = 0;
  bool success = false;
  double shaped = 0;  // shaped reward of the last step
};
// One step of an evaluation episode: the action taken at step `step` (0, 1,
// ...) and what came of it; `env` holds the state after it.
struct EpisodeStep {
  int episode = 0;
  int step = 0;
  const std::vector<float>& action;
  const sim::StepResult& result;
};
// What `ddpgfd eval --episodes-csv` and `--trace` write, called as the
// episodes run; either may be empty.
struct EvaluationHooks {
  std::function<void(const EpisodeEnd& end, const sim::Environment& env)> on_end;
  std::function<void(const EpisodeStep& step, const sim::Environment& env)> on_step;
};

// `episodes` episodes of the deterministic policy (no noise) from seeds
// seed_base, seed_base + 1, ... (disjoint from training). success_steps, when
// given, gets the mean steps of the successful ones.
CurvePoint Evaluate(const TrainConfig& c, const ActFn& act, sim::Environment& env, int episodes, uint64_t seed_base,
                    double* success_steps = nullptr, const EvaluationHooks& hooks = {});

// curve.csv, summary.json (with `extra`'s keys added) and curve.png (gnuplot) in c.out.
void WriteRunOutputs(const TrainConfig& c, const TrainResult& result, const nlohmann::json& extra);

}  // namespace ddpgfd::train
