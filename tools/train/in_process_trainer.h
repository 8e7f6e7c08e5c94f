#pragma once

#include <functional>
#include <string>
#include <vector>

#include "tools/train/takeover.h"
#include "tools/train/train_config.h"

namespace ddpgfd::train {

struct CurvePoint {
  int64_t env_step = 0;
  double success_rate = 0;
  double mean_return = 0;   // of the reward that trains
  double mean_shaped = 0;   // shaped reward at each episode's end, in [0, 1]
  double wall_s = 0;        // seconds from the run's start to this point's evaluation
};

struct TrainResult {
  std::vector<CurvePoint> curve;
  CurvePoint final_eval;        // final_eval_episodes episodes, no noise
  int demos = 0;                // demonstrations loaded
  double demo_success = 0;      // of the scripted demonstrator's attempts (1 for a log)
  double demo_mean_steps = 0;
  double success_mean_steps = 0;  // steps of the final evaluation's successful episodes
  int64_t env_steps = 0;
  int64_t updates = 0;
  double wall_s = 0;
  Takeover::Counts takeovers;   // --takeover (in process only)
};

// actor -> replay -> learner in one process: demonstrations into the permanent
// region, k pre-training updates on them, then per environment step an action
// pi(s) + N(0, noise), and updates_per_step prioritized DDPGfD updates (or
// behaviour-cloning steps for algo = bc). Writes curve.csv, summary.json,
// policy.nn and curve.png into config.out when set. `progress` gets one line
// per curve point.
TrainResult Train(const TrainConfig& config, const std::function<void(const std::string&)>& progress = {});

}  // namespace ddpgfd::train
