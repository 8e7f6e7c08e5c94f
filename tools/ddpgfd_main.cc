// ddpgfd: the project's command line. `ddpgfd train ...` trains in one process.
#include <spdlog/spdlog.h>

#include <cstdio>

#include "common/error.h"
#include "common/logging.h"
#include "tools/train/in_process_trainer.h"

using namespace ddpgfd;

int main(int argc, char** argv) {
  CLI::App app{"ddpgfd: DDPG from Demonstrations for insertion tasks"};
  app.name("ddpgfd");
  app.require_subcommand(1);
  CLI::App* train_cmd = app.add_subcommand("train", "train a policy in one process (actor -> replay -> learner)");
  train::TrainConfig config;
  std::string log_level = "info";
  bool no_demos = false;
  ConfigRegistry registry;
  train::RegisterTrainConfig(registry, config);
  registry.Add("log-level", &log_level, "trace|debug|info|warn|error");
  train_cmd->add_flag("--no-demos", no_demos, "no demonstrations: plain DDPG (same machinery)");
  if (auto code = ParseCommandLine(app, registry, argc, argv, train_cmd)) return *code;
  try {
    SetupLogging("ddpgfd", log_level);
    if (no_demos) config.demos = 0;
    if (config.out.empty()) throw StartupError("--out: an output directory is required");
    config.Validate();
    spdlog::info("effective config:\n{}", registry.Dump());
    const auto result = train::Train(config, [](const std::string& line) { spdlog::info("{}", line); });
    std::printf("final evaluation: %.1f%% success over %d episodes (mean return %.2f), %ld updates in %.1f s\n",
                100.0 * result.final_eval.success_rate, config.final_eval_episodes, result.final_eval.mean_return,
                static_cast<long>(result.updates), result.wall_s);
    std::printf("wrote %s/curve.csv, summary.json, policy.nn, curve.png\n", config.out.c_str());
  } catch (const StartupError& e) {
    spdlog::critical("{}", e.what());
    return 2;
  }
  return 0;
}
