// ddpgfd-mirror: republishes DDS channels onto LCM so lcm-spy / lcm-logger see them.
#include <spdlog/spdlog.h>

#include <csignal>
#include <thread>

#include "common/bus/bus.h"
#include "common/bus/mirror.h"
#include "common/error.h"
#include "common/logging.h"
#include "tools/signal_wait.h"

int main(int argc, char** argv) {
  using namespace ddpgfd;
  BlockTerminationSignals();
  bus::BusConfig bus_config;
  bus::MirrorConfig mirror_config;
  std::string log_level = "info";
  ConfigRegistry registry;
  bus::RegisterBusConfig(registry, bus_config);
  bus::RegisterMirrorConfig(registry, mirror_config);
  registry.Add("log_level", &log_level, "trace|debug|info|warn|error");
  CLI::App app{"Republishes DDS channels (transitions, samples, priorities, weights) onto the LCM "
               "training URL at a bounded rate, for lcm-spy and lcm-logger."};
  app.name("ddpgfd-mirror");
  if (auto code = ParseCommandLine(app, registry, argc, argv)) return *code;
  try {
    SetupLogging("mirror", log_level);
    spdlog::info("effective config:\n{}", registry.Dump());
    bus::Bus bus(bus_config);
    bus::Mirror mirror(bus, mirror_config);
    spdlog::info("mirroring {} channel(s) at <= {} Hz each onto {}", mirror.channels().size(),
                 mirror_config.max_rate_hz, bus_config.lcm_training_url);
    WaitForTerminationSignal();
    for (const auto& name : mirror.channels()) {
      const auto s = mirror.Stats(name);
      spdlog::info("{}: received {} forwarded {} skipped {} errors {}", name, s.received, s.forwarded, s.skipped,
                   s.errors);
    }
  } catch (const StartupError& e) {
    spdlog::critical("{}", e.what());
    return 2;
  }
  return 0;
}
