// ddpgfd-replay: the standalone prioritized-replay server.
#include <spdlog/spdlog.h>

#include "common/bus/bus.h"
#include "common/error.h"
#include "common/logging.h"
#include "replay_server/replay_service.h"
#include "tools/signal_wait.h"

int main(int argc, char** argv) {
  using namespace ddpgfd;
  BlockTerminationSignals();
  bus::BusConfig bus_config;
  replay::ReplayServiceConfig config;
  std::string log_level = "info";
  ConfigRegistry registry;
  bus::RegisterBusConfig(registry, bus_config);
  replay::RegisterReplayServiceConfig(registry, config);
  registry.Add("log_level", &log_level, "trace|debug|info|warn|error");
  CLI::App app{"The prioritized replay server: loads demonstration logs, ingests actors' transitions over DDS "
               "(acknowledged once logged), answers learners' sample requests and priority updates, holds the "
               "replay ratio, persists what it holds. Exit codes: 0 clean stop, 2 bad config or start-up failure."};
  app.name("ddpgfd-replay");
  if (auto code = ParseCommandLine(app, registry, argc, argv)) return *code;
  try {
    SetupLogging("replay", log_level);
    spdlog::info("effective config:\n{}", registry.Dump());
    bus::Bus bus(bus_config);
    replay::ReplayService service(bus, config);
    spdlog::info("serving: {} items ({} demonstrations)", service.size(), service.num_demos());
    WaitForTerminationSignal();
    const auto c = service.counters();
    spdlog::info("stopping: stored {} batches ({} transitions), {} duplicates, {} refused, {} responses",
                 c.batches_stored, c.transitions_stored, c.duplicate_batches, c.rejected_batches, c.responses);
  } catch (const StartupError& e) {
    spdlog::critical("{}", e.what());
    return 2;
  }
  return 0;
}
