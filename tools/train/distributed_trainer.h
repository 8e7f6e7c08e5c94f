#pragma once

#include <functional>
#include <string>

#include "tools/train/in_process_trainer.h"

namespace ddpgfd::train {

// `ddpgfd train --robot`: the real-time robot stack on this host beside the learning stack.
struct RobotOptions {
  bool enabled = false;
  int actors = 1;                       // robot actors (ids kFirstActorId, +1, ...; one arm: 1)
  std::string driver_backend = "mujoco_twin";  // ddpgfd-driver's driver.backend (a real arm: vendor)
  std::string key_file;                 // robot-bus key file ("": a new one, OUT/robot.keys)
  std::string safety_config;            // ddpgfd-safety's config ("": deploy/config/safety-contact.toml beside the build)
  std::string policy;                   // robot actors start with this policy file ("": untrained weights until the learner's)
  double minutes = 0;                   // stop after this much robot (wall) time (0: at env_steps robot steps)
  int eval_every_episodes = 5;          // every k-th robot episode acts without noise: the robot's own curve
  bool auto_clear = false;              // twin only: clear a gate fault 2 s after it latched, as an operator would (counted)
  static constexpr int kFirstActorId = 500;
};

struct DistributedOptions {
  int actors = 2;           // sim actors
  bool evaluator = true;    // one evaluator process (the curve)
  bool mirror = false;      // also ddpgfd-mirror: DDS streams onto LCM for lcm-spy
  int publish_every = 100;  // learner updates between weight publications
  std::string bin_dir;      // where the ddpgfd-* programs are ("" : next to this one)
  // The stack's DDS: host-local (loopback only) on a domain of this run's own
  // (-1: derived from the launcher's pid, never 0, the LAN's and ROS 2's
  // default), unless a Cyclone config (XML or file://) is given.
  int dds_domain = -1;
  std::string dds_config;
  // DDS Security for the stack: "" (default) fresh credentials in a temporary
  // directory, removed at the end; a directory made by `ddpgfd security
  // init`; or "off".
  std::string dds_security;
  // A training sim actor whose env steps (in its --summary_out file) do not
  // move for this long ends the run with an error naming it.
  double actor_silence_s = 120;
  RobotOptions robot;
};

// The local launcher: ddpgfd-replay + ddpgfd-learner + N ddpgfd-actor (+ an
// evaluator) as separate processes on this host, until the actors have taken
// config.env_steps steps; then a clean stop (SIGTERM) and the same outputs
// as Train(): curve.csv (from the evaluator's episodes), summary.json,
// policy.nn (the learner's), curve.png, plus checkpoints/, replay/ (the
// transition log) and logs/ (each process's output); SIGINT or SIGTERM stops
// the stack early and still writes them. `progress` gets one
// line per second.
//
// With options.robot.enabled (`ddpgfd train --robot`), also the robot stack:
// ddpgfd-driver (the MuJoCo twin by default), ddpgfd-safety and the robot
// actors (`ddpgfd-actor --env robot`, never waiting), started before the
// learning processes and stopped after them, so the arm is held by the gate
// while anything else starts or stops. env_steps then counts the robot's
// steps (sim actors beside it add transitions to the same replay), and the
// run also writes robot_curve.csv (robot minutes, noise-free robot
// episodes' success) and the robot's figures in summary.json
// ("robot": minutes_to_90, final_success, gate_faults, ...).
TrainResult TrainDistributed(const TrainConfig& config, const DistributedOptions& options,
                             const std::function<void(const std::string&)>& progress = {});

}  // namespace ddpgfd::train
