#include "tools/eval/eval_commands.h"

#include <cstdio>

#include "common/error.h"
#include "common/logging.h"
#include "common/process/run_service.h"

namespace ddpgfd::eval {

EvalCommands::EvalCommands(CLI::App& app) {
  eval_cmd_ = app.add_subcommand(
      "eval",
      "run a policy file's episodes without noise and print its success rate, steps per successful episode and shaped "
      "reward: in simulation (default), or with --robot on the arm or the MuJoCo twin through the safety gate "
      "(ddpgfd-driver and ddpgfd-safety running; this runs the robot path's evaluator, ddpgfd-actor --env robot "
      "--eval true, as in docs/RESULTS.md \"Sim to twin\"). Exit 2 with one line for bad input.");
  eval_cmd_->add_option("--policy", eval_.policy, "policy file (policy.nn of ddpgfd train)")->required();
  eval_cmd_->add_option("--task", eval_.task, "task: slot, peg, drive, clip, cable")->capture_default_str();
  eval_cmd_->add_option("--episodes", eval_.episodes, "episodes to run")->capture_default_str();
  eval_cmd_->add_option("--seed", eval_.seed,
                        "the episodes of `ddpgfd train --seed S`'s final evaluation (eval --seed S --episodes 50 repeats "
                        "its summary.json)")
      ->capture_default_str();
  eval_cmd_->add_option("--reward", eval_reward_, "the reward of the mean return: sparse | shaped")
      ->capture_default_str()->check(CLI::IsMember({"sparse", "shaped"}));
  eval_cmd_->add_flag("--json", eval_json_, "print the result as one JSON object");
  eval_cmd_->add_option("--episodes-csv", eval_.episodes_csv,
                        "also write FILE: a row per episode (seed, success, steps, final shaped reward, and on the "
                        "insertion tasks the goal distance and the plug's mean tip-to-goal offset x y z in the socket's "
                        "frame, mm: where a policy that fails ends up)");
  eval_cmd_->add_option("--trace", eval_.trace,
                        "also write FILE: a row per step of every episode (the action a0.., the shaped reward, success, "
                        "and on the insertion tasks the goal distance, the tip-to-goal offset x y z in the socket's "
                        "frame in mm, and the plug's own joints by name, e.g. clip's prong hinges in rad; when the policy "
                        "file holds the critic, as ddpgfd train's does, Q(s, a) and dQ/da0..: how a policy that fails "
                        "moves, and whether its critic is flat there)");
  eval_cmd_->add_flag("--robot", eval_robot_,
                      "through the safety gate: the arm (or the twin) instead of simulation; needs --robot.key_file");
  eval_cmd_->add_option("--robot.key_file", robot_.key_file, "--robot: robot-bus key file (the actor's key)");
  eval_cmd_->add_option("--robot.actor_id", robot_.actor_id, "--robot: this actor's source id (in safety.actor_ids)")
      ->capture_default_str();
  eval_cmd_->add_option("--robot.scene", robot_.scene, "--robot: who answers scene resets: twin | operator")
      ->capture_default_str()->check(CLI::IsMember({"twin", "operator"}));
  eval_cmd_->add_option("--lcm-robot-url", robot_.lcm_robot_url, "--robot: LCM URL of the robot bus (default: the project's)");

  render_cmd_ = app.add_subcommand(
      "render",
      "run a policy file's episodes without noise in simulation and draw them with MuJoCo's renderer offscreen (EGL, "
      "no display needed): OUT/episode_NNN/frame_NNNN.png, OUT/episode_NNN.gif and OUT/render.json. Exit 2 with one "
      "line for bad input or when no OpenGL context can be made.");
  render_cmd_->add_option("--policy", render_.policy, "policy file (policy.nn of ddpgfd train)")->required();
  render_cmd_->add_option("--task", render_.task, "task: peg, drive, clip, cable")->capture_default_str();
  render_cmd_->add_option("--out", render_.out, "output directory")->required();
  render_cmd_->add_option("--episodes", render_.episodes, "episodes to render")->capture_default_str();
  render_cmd_->add_option("--width", render_.width, "frame width in pixels")->capture_default_str();
  render_cmd_->add_option("--height", render_.height, "frame height in pixels")->capture_default_str();
  render_cmd_->add_option("--fps", render_.fps,
                          "frames per second of simulated time, sampled from the 2 ms physics steps (25: the GIF plays "
                          "in real time)")
      ->capture_default_str();
  render_cmd_->add_option("--seed", render_.seed, "the episodes of `ddpgfd eval --seed S` (episode k is eval's k-th)")
      ->capture_default_str();
}

std::optional<int> EvalCommands::Run() const {
  if (eval_cmd_->parsed()) return RunEval();
  if (render_cmd_->parsed()) return RunRender();
  return std::nullopt;
}

int EvalCommands::RunEval() const {
  return ExitCodeOf([&] {
    SetupLogging("ddpgfd", "warn");
    EvalOptions options = eval_;
    options.reward = eval_reward_ == "shaped" ? core::RewardKind::kShaped : core::RewardKind::kSparse;
    if (eval_robot_) {
      if (!options.episodes_csv.empty()) throw StartupError("--episodes-csv: only in simulation, not with --robot");
      if (!options.trace.empty()) throw StartupError("--trace: only in simulation, not with --robot");
      const RobotEvalResult r = EvaluateOnRobot(options, robot_);
      std::printf("%s\n", eval_json_ ? RobotEvalResultJson(options, r).dump().c_str() : FormatRobotEvalResult(options, r).c_str());
      return 0;
    }
    if (!robot_.key_file.empty()) throw StartupError("--robot.key_file: only with --robot");
    const EvalResult r = EvaluatePolicy(options);
    std::printf("%s\n", eval_json_ ? EvalResultJson(options, r).dump().c_str() : FormatEvalResult(options, r).c_str());
    return 0;
  });
}

int EvalCommands::RunRender() const {
  return ExitCodeOf([&] {
    SetupLogging("ddpgfd", "warn");
    const render::RenderResult r = render::RenderEpisodes(render_);
    int successes = 0;
    for (size_t i = 0; i < r.episodes.size(); ++i) {
      const render::RenderedEpisode& e = r.episodes[i];
      successes += e.success ? 1 : 0;
      std::printf("episode %zu: %s after %d steps; %d frames (%.2f s simulated) in %s/; animated: %s\n", i,
                  e.success ? "inserted" : "not inserted", e.steps, e.frames, e.sim_seconds, e.frames_dir.c_str(),
                  e.gif.c_str());
    }
    std::printf("rendered %d episode(s) of %s on %s (%d inserted) with %s; %s/render.json\n",
                static_cast<int>(r.episodes.size()), render_.policy.c_str(), render_.task.c_str(), successes, r.gl.c_str(),
                render_.out.c_str());
    return 0;
  });
}

}  // namespace ddpgfd::eval
