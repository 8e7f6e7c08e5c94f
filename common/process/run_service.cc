#include "common/process/run_service.h"

#include <spdlog/spdlog.h>

#include <exception>

#include "common/error.h"
#include "common/logging.h"
#include "common/process/signal_wait.h"
#include "common/process/process_identity.h"

namespace ddpgfd {

int ExitCodeOf(const std::function<int()>& body) {
  try {
    return body();
  } catch (const StartupError& e) {
    spdlog::critical("{}", e.what());
  } catch (const std::exception& e) {
    // Not a StartupError (a library's own exception): still a clear line.
    spdlog::critical("start-up failed: {}", e.what());
  }
  return 2;
}

int RunService(int argc, char** argv, const ServiceSpec& spec, ConfigRegistry& registry,
               const std::function<void()>& run) {
  BlockTerminationSignals();
  std::string log_level = "info";
  registry.Add("log_level", &log_level, "trace|debug|info|warn|error");
  CLI::App app{spec.description + " Exit codes: 0 clean stop, 2 bad config or start-up failure."};
  app.name(spec.program);
  if (auto code = ParseCommandLine(app, registry, argc, argv)) return *code;
  return ExitCodeOf([&] {
    SetupLogging(spec.role ? spec.role() : spec.program, log_level);
    (void)ThisProcess();  // its start time: now
    spdlog::info("effective config:\n{}", registry.Dump());
    run();
    return 0;
  });
}

}  // namespace ddpgfd
