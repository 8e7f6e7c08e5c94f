#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

#include "tools/eval/policy_eval.h"

namespace ddpgfd::eval {

// `ddpgfd eval --robot`: the policy on the arm (or the MuJoCo twin) through
// the safety gate. It runs the robot path's own evaluator,
//   ddpgfd-actor --env robot --eval true --policy FILE --max_episodes N ...
// (docs/RESULTS.md "Sim to twin"), and reports from that actor's
// --summary_out file. ddpgfd-driver and ddpgfd-safety must be running with
// the same key file, and the gate must allow actor_id (safety.actor_ids).
struct RobotEvalOptions {
  std::string key_file;         // robot-bus key file (the actor's key)
  int32_t actor_id = 1;         // this actor's source id
  std::string scene = "twin";   // who answers scene resets: twin | operator
  std::string lcm_robot_url;    // "" = the default robot URL
  std::string actor_program;    // "" = ddpgfd-actor beside this program (or ../actor/ in a build tree)
};

struct RobotEvalResult {
  int32_t episodes = 0;          // finished, noise-free
  int32_t successes = 0;
  int64_t aborted_episodes = 0;  // a gate fault in flight: not scored
  double success_rate = 0;
  double mean_steps = 0;         // control steps per finished episode (the actor counts no per-success steps)
  double mean_shaped_return = 0;
  double mean_final_shaped = 0;  // shaped reward at each episode's end
  int actor_exit_code = 0;
};

// Runs the actor to the end of options.episodes episodes; throws StartupError
// when it cannot start, fails, or leaves no summary.
RobotEvalResult EvaluateOnRobot(const EvalOptions& options, const RobotEvalOptions& robot);

std::string FormatRobotEvalResult(const EvalOptions& options, const RobotEvalResult& result);
nlohmann::json RobotEvalResultJson(const EvalOptions& options, const RobotEvalResult& result);

}  // namespace ddpgfd::eval
