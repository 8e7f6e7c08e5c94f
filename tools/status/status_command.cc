#include "tools/status/status_command.h"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "common/bus/bus.h"
#include "common/error.h"
#include "common/mutex.h"
#include "common/process/run_service.h"
#include "common/process/signal_wait.h"
#include "common/time.h"
#include "tools/status/fleet_view.h"

namespace ddpgfd::status {

namespace {

// One write(2) per frame: stdout on a terminal is line-buffered (its buffer ~1 KiB), so printf would
// hand a five-row view over in pieces and a reader would see a half-drawn frame.
void WriteFrame(const std::string& frame) {
  std::fflush(stdout);
  size_t done = 0;
  while (done < frame.size()) {
    const ssize_t n = write(STDOUT_FILENO, frame.data() + done, frame.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the terminal went away; the view ends on the next signal
    done += static_cast<size_t>(n);
  }
}

void CheckOptions(const StatusOptions& o) {
  auto seconds = [](double v, const char* name) {
    if (!(v > 0.0 && v <= 3600.0)) throw StartupError(std::string("--") + name + ": must be in (0, 3600] seconds");
  };
  seconds(o.listen_s, "listen-s");
  seconds(o.refresh_s, "refresh-s");
  seconds(o.silence_s, "silence-s");
  if (o.json && !o.once) throw StartupError("--json: only with --once (the live view is text)");
}

}  // namespace

StatusCommand::StatusCommand(CLI::App& app) {
  cmd_ = app.add_subcommand("status",
                            "a live view (like top) of every ddpgfd process on the buses, from its telemetry: role, "
                            "host, pid, uptime, env steps/s, updates/s, ingest/s, replay ratio and size, weights "
                            "version, gate state and jitter, drops; processes gone silent say so");
  cmd_->add_flag("--once", options_.once, "listen --listen-s, print one view and exit (1 if no process was heard)");
  cmd_->add_flag("--json", options_.json, "with --once: one JSON object instead of the table");
  cmd_->add_option("--listen-s", options_.listen_s, "with --once: seconds to listen")->capture_default_str();
  cmd_->add_option("--refresh-s", options_.refresh_s, "seconds between redraws")->capture_default_str();
  cmd_->add_option("--silence-s", options_.silence_s, "a process unheard this long is shown as silent")
      ->capture_default_str();
  cmd_->add_flag("--no-robot", no_robot_, "only the training URL (not SAFETY_STATUS / ROBOT_STATE on the robot URL)");
  cmd_->add_option("--lcm-training-url", bus_.lcm_training_url, "LCM URL of the training telemetry")
      ->capture_default_str();
  cmd_->add_option("--lcm-robot-url", bus_.lcm_robot_url, "LCM URL of the robot bus")->capture_default_str();
}

std::optional<int> StatusCommand::Run() const {
  if (!cmd_->parsed()) return std::nullopt;
  return ExitCodeOf([&] {
    StatusOptions options = options_;
    options.robot = !no_robot_;
    bus::BusConfig config = bus_;
    config.Validate();
    return RunStatus(config, options);
  });
}

int RunStatus(const bus::BusConfig& bus_config, const StatusOptions& options) {
  CheckOptions(options);
  BlockTerminationSignals();  // before the bus starts its threads
  bus::Bus bus(bus_config);
  Mutex mutex;
  FleetView view(options.silence_s);
  std::vector<bus::Subscription> subscriptions;
  auto observe = [&](const auto& m) {
    const int64_t now = NowUtime();
    MutexLock lock(mutex);
    view.Observe(m, now);
  };
  subscriptions.push_back(bus.Subscribe<ddpgfd_msgs::actor_stats_t>(bus::kActorStats, observe));
  subscriptions.push_back(bus.Subscribe<ddpgfd_msgs::learner_stats_t>(bus::kLearnerStats, observe));
  subscriptions.push_back(bus.Subscribe<ddpgfd_msgs::replay_stats_t>(bus::kReplayStats, observe));
  if (options.robot) {
    subscriptions.push_back(bus.Subscribe<ddpgfd_msgs::safety_status_t>(bus::kSafetyStatus, observe));
    subscriptions.push_back(bus.Subscribe<ddpgfd_msgs::robot_state_t>(bus::kRobotState, observe));
  }

  if (options.once) {
    (void)TerminationSignalWithin(std::llround(options.listen_s * 1000.0));
    subscriptions.clear();
    MutexLock lock(mutex);
    const int64_t now = NowUtime();
    const bool heard = !view.Rows(now).empty();
    if (options.json) {
      std::printf("%s\n", view.Json(now).dump().c_str());
    } else if (heard) {
      std::printf("%s", view.Table(now).c_str());
    } else {
      std::printf("no ddpgfd process heard in %.1f s (training URL %s%s)\n", options.listen_s,
                  bus_config.lcm_training_url.c_str(),
                  options.robot ? (", robot URL " + bus_config.lcm_robot_url).c_str() : "");
    }
    std::fflush(stdout);
    return heard ? 0 : 1;
  }

  // Live: redrawn in place on a terminal (like top), one view after another otherwise.
  const bool terminal = isatty(STDOUT_FILENO) == 1;
  do {
    std::string text;
    {
      MutexLock lock(mutex);
      text = view.Table(NowUtime());
    }
    WriteFrame(terminal ? "\x1b[H\x1b[2J" + text + "(Ctrl-C to quit)\n" : text + "\n");
  } while (!TerminationSignalWithin(std::llround(options.refresh_s * 1000.0)));
  return 0;
}

}  // namespace ddpgfd::status
