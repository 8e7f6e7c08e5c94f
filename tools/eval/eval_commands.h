#pragma once

#include <CLI/CLI.hpp>

#include <optional>

#include "tools/eval/policy_eval.h"
#include "tools/eval/robot_eval.h"
#include "tools/render/episode_render.h"

namespace ddpgfd::eval {

// The `ddpgfd eval` and `ddpgfd render` subcommands ("see what was learned"):
// Add() declares them on the CLI app before it parses; Run() does the one
// that was given, if any. Bad input is one line naming the cause and exit 2.
class EvalCommands {
 public:
  explicit EvalCommands(CLI::App& app);
  // The exit code of the subcommand that was parsed; nullopt when neither was.
  std::optional<int> Run() const;

 private:
  int RunEval() const;
  int RunRender() const;

  CLI::App* eval_cmd_ = nullptr;
  CLI::App* render_cmd_ = nullptr;
  EvalOptions eval_;
  std::string eval_reward_ = "sparse";
  bool eval_json_ = false;
  bool eval_robot_ = false;
  RobotEvalOptions robot_;
  render::RenderOptions render_;
};

}  // namespace ddpgfd::eval
