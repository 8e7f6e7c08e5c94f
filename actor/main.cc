// ddpgfd-actor: one simulated environment acting for the learner (or an evaluator).
#include <spdlog/spdlog.h>

#include "actor/actor_service.h"
#include "common/bus/bus.h"
#include "common/error.h"
#include "common/logging.h"
#include "tools/signal_wait.h"

int main(int argc, char** argv) {
  using namespace ddpgfd;
  BlockTerminationSignals();
  bus::BusConfig bus_config;
  actor::ActorServiceConfig config;
  std::string log_level = "info";
  ConfigRegistry registry;
  bus::RegisterBusConfig(registry, bus_config);
  actor::RegisterActorServiceConfig(registry, config);
  registry.Add("log_level", &log_level, "trace|debug|info|warn|error");
  CLI::App app{"A simulated actor: acts with the newest policy weights plus Gaussian noise, streams each episode's "
               "transitions to ddpgfd-replay until acknowledged, reports episodes; --eval acts without noise and "
               "sends nothing. Exit codes: 0 clean stop, 2 bad config or start-up failure."};
  app.name("ddpgfd-actor");
  if (auto code = ParseCommandLine(app, registry, argc, argv)) return *code;
  try {
    SetupLogging(config.eval ? "evaluator" : "actor", log_level);
    spdlog::info("effective config:\n{}", registry.Dump());
    bus::Bus bus(bus_config);
    actor::ActorService service(bus, config);
    RunUntilTerminationSignal([&] { service.Run(); }, [&] { service.Stop(); });
    spdlog::info("stopped after {} env steps, {} batches, weights version {}", service.env_steps(),
                 service.batches_sent(), service.policy_version());
  } catch (const StartupError& e) {
    spdlog::critical("{}", e.what());
    return 2;
  }
  return 0;
}
