#include "tools/eval/robot_eval.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include "common/bus/bus_config.h"
#include "common/error.h"
#include "common/process/child_process.h"

namespace ddpgfd::eval {

namespace fs = std::filesystem;

namespace {

std::string FindActorProgram(const std::string& given) {
  if (!given.empty()) return given;
  const fs::path dir = fs::read_symlink("/proc/self/exe").parent_path();
  for (const fs::path& candidate : {dir / "ddpgfd-actor", dir / ".." / "actor" / "ddpgfd-actor"}) {
    if (fs::exists(candidate)) return fs::canonical(candidate).string();
  }
  throw StartupError("--robot: cannot find ddpgfd-actor next to ddpgfd (" + dir.string() + ")");
}

double Number(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
}

}  // namespace

RobotEvalResult EvaluateOnRobot(const EvalOptions& options, const RobotEvalOptions& robot) {
  options.Validate();
  if (robot.key_file.empty()) throw StartupError("--robot.key_file: the robot bus's key file is needed with --robot");
  std::error_code ec;
  if (!fs::is_regular_file(robot.key_file, ec)) throw StartupError("--robot.key_file: " + robot.key_file + " is not a file");
  const std::string actor = FindActorProgram(robot.actor_program);
  const fs::path dir = fs::temp_directory_path() / ("ddpgfd-eval-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string summary = (dir / "robot-eval.json").string();
  // The evaluator needs no training domain: Cyclone on this host only, on a
  // domain of its own (never 0), so it joins no lab's DDS.
  std::vector<std::string> argv{actor,
                                "--env", "robot",
                                "--eval", "true",
                                "--task", options.task,
                                "--policy", options.policy,
                                "--max_episodes", std::to_string(options.episodes),
                                // Scored over every episode (one weights version: the file's); an episode
                                // the gate aborts counts against eval_episodes but not max_episodes.
                                "--eval_episodes", "1000000",
                                "--seed", std::to_string(options.seed),
                                "--reward", std::string(core::Name(options.reward)),
                                "--actor_id", std::to_string(robot.actor_id),
                                "--robot.key_file", robot.key_file,
                                "--robot.scene", robot.scene,
                                "--summary_out", summary,
                                "--bus.dds_config", bus::HostLocalDdsConfig(),
                                "--bus.dds_domain_id", std::to_string(1 + getpid() % 230)};
  if (!robot.lcm_robot_url.empty()) argv.insert(argv.end(), {"--bus.lcm_robot_url", robot.lcm_robot_url});
  RobotEvalResult r;
  {
    ChildProcess child(argv);  // its log lines go to our stderr; its stdout is relayed there too
    std::optional<int> status;
    while (!status) {
      while (auto line = child.ReadLine(500)) std::fprintf(stderr, "%s\n", line->c_str());
      status = child.Wait(500);
    }
    r.actor_exit_code = *status;
  }
  std::ifstream in(summary);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  fs::remove_all(dir, ec);
  if (r.actor_exit_code != 0 || !j.is_object() || !j.contains("recent")) {
    throw StartupError("--robot: ddpgfd-actor exited " + std::to_string(r.actor_exit_code) +
                       (j.is_object() ? "" : " and left no summary") + " (its log is above)");
  }
  const nlohmann::json& recent = j["recent"];
  r.episodes = static_cast<int32_t>(Number(recent, "episodes"));
  r.successes = static_cast<int32_t>(Number(recent, "successes"));
  r.aborted_episodes = static_cast<int64_t>(Number(j, "aborted_episodes"));
  r.success_rate = r.episodes > 0 ? static_cast<double>(r.successes) / r.episodes : 0.0;
  const double all_episodes = Number(j, "episodes");
  r.mean_steps = all_episodes > 0 ? Number(j, "env_steps") / all_episodes : 0.0;
  r.mean_shaped_return = Number(recent, "mean_shaped_return");
  r.mean_final_shaped = Number(recent, "mean_final_shaped");
  return r;
}

std::string FormatRobotEvalResult(const EvalOptions& options, const RobotEvalResult& r) {
  char line[400];
  std::snprintf(line, sizeof(line),
                "%s on %s through the gate: %.1f%% success (%d of %d episodes, %ld aborted by the gate), %.1f steps per "
                "episode, shaped reward at the end %.3f",
                options.policy.c_str(), options.task.c_str(), 100.0 * r.success_rate, r.successes, r.episodes,
                static_cast<long>(r.aborted_episodes), r.mean_steps, r.mean_final_shaped);
  return line;
}

nlohmann::json RobotEvalResultJson(const EvalOptions& options, const RobotEvalResult& r) {
  return {{"policy", options.policy},
          {"task", options.task},
          {"env", "robot"},
          {"episodes", r.episodes},
          {"successes", r.successes},
          {"success_rate", r.success_rate},
          {"aborted_episodes", r.aborted_episodes},
          {"mean_steps", r.mean_steps},
          {"mean_final_shaped", r.mean_final_shaped},
          {"mean_shaped_return", r.mean_shaped_return}};
}

}  // namespace ddpgfd::eval
