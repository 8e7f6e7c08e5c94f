#pragma once

#include <functional>
#include <string>

#include "common/config/config_registry.h"

namespace ddpgfd {

struct ServiceSpec {
  std::string program;      // e.g. "ddpgfd-replay" (--help, messages)
  std::string description;  // --help text (exit codes are appended)
  // Tag of the log lines, read after the config is parsed (an actor logs as
  // "evaluator" when --eval is set).
  std::function<std::string()> role;
};

// The skeleton every service main shares. SIGINT and SIGTERM are blocked
// before any thread starts (they then wait for signal_wait.h's calls instead
// of killing the process); `registry` (plus log_level, added here) is parsed
// from flags and --config; logging is set up and the effective config
// logged; then `run` does the work and returns on a signal or by itself.
// Exit code: 0 after a clean stop; 2 for a bad flag or config, and for any
// exception that reaches here (StartupError or not), with one line naming
// the cause. Never a signal.
int RunService(int argc, char** argv, const ServiceSpec& spec, ConfigRegistry& registry,
               const std::function<void()>& run);

// For a main that is not a service (ddpgfd): runs `body`, mapping every
// exception to one critical log line and exit 2.
int ExitCodeOf(const std::function<int()>& body);

}  // namespace ddpgfd
