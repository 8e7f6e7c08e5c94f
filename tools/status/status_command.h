#pragma once

#include <CLI/CLI.hpp>

#include <optional>

#include "common/bus/bus_config.h"

namespace ddpgfd::status {

struct StatusOptions {
  bool once = false;       // listen listen_s, print one view, exit
  bool json = false;       // --once: JSON instead of the table
  bool robot = true;       // also the robot bus (SAFETY_STATUS, ROBOT_STATE)
  double listen_s = 3.0;   // --once: how long to listen (telemetry comes at 1 Hz)
  double refresh_s = 1.0;  // live view: redraw period
  double silence_s = 5.0;  // a process unheard this long is shown as silent
};

// `ddpgfd status`: every process on the buses from its telemetry (ACTOR_STATS,
// LEARNER_STATS, REPLAY_STATS on the training URL; SAFETY_STATUS and
// ROBOT_STATE on the robot URL), as a live view redrawn every refresh_s until
// SIGINT / SIGTERM (cleared and redrawn in place on a terminal, one view after
// another otherwise), or once. Returns the exit code: 0, or with --once 1 when
// no process was heard. Listens on LCM only: it never joins the DDS domain.
int RunStatus(const bus::BusConfig& bus_config, const StatusOptions& options);

// The `ddpgfd status` subcommand: declared on the app before it parses; Run()
// runs it when it was given (bad options: one line, exit 2).
class StatusCommand {
 public:
  explicit StatusCommand(CLI::App& app);
  std::optional<int> Run() const;

 private:
  CLI::App* cmd_ = nullptr;
  StatusOptions options_;
  bool no_robot_ = false;
  bus::BusConfig bus_;
};

}  // namespace ddpgfd::status
