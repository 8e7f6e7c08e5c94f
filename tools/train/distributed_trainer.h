#pragma once

#include <functional>
#include <string>

#include "tools/train/in_process_trainer.h"

namespace ddpgfd::train {

struct DistributedOptions {
  int actors = 2;           // sim actors
  bool evaluator = true;    // one evaluator process (the curve)
  bool mirror = false;      // also ddpgfd-mirror: DDS streams onto LCM for lcm-spy
  int publish_every = 100;  // learner updates between weight publications
  std::string bin_dir;      // where the ddpgfd-* programs are ("" : next to this one)
};

// The local launcher: ddpgfd-replay + ddpgfd-learner + N ddpgfd-actor (+ an
// evaluator) as separate processes on this host, until the actors have taken
// config.env_steps steps; then a clean stop (SIGTERM) and the same outputs
// as Train(): curve.csv (from the evaluator's episodes), summary.json,
// policy.nn (the learner's), curve.png, plus checkpoints/, replay/ (the
// transition log) and logs/ (each process's output); SIGINT or SIGTERM stops
// the stack early and still writes them. `progress` gets one
// line per second.
TrainResult TrainDistributed(const TrainConfig& config, const DistributedOptions& options,
                             const std::function<void(const std::string&)>& progress = {});

}  // namespace ddpgfd::train
