// ddpgfd-mirror: republishes DDS channels onto LCM so lcm-spy / lcm-logger see them.
#include <spdlog/spdlog.h>

#include "common/bus/bus.h"
#include "common/bus/mirror.h"
#include "common/process/run_service.h"
#include "common/process/signal_wait.h"
#include "common/process/systemd_notify.h"

int main(int argc, char** argv) {
  using namespace ddpgfd;
  bus::BusConfig bus_config;
  bus::MirrorConfig mirror_config;
  ConfigRegistry registry;
  bus::RegisterBusConfig(registry, bus_config);
  bus::RegisterMirrorConfig(registry, mirror_config);
  const ServiceSpec spec{"ddpgfd-mirror",
                         "Republishes DDS channels (transitions, samples, priorities, weights) onto the LCM "
                         "training URL at a bounded rate, for lcm-spy and lcm-logger.",
                         [] { return "mirror"; }};
  return RunService(argc, argv, spec, registry, [&] {
    if (bus_config.dds_role.empty()) bus_config.dds_role = spec.role();  // its DDS Security certificate
    bus::Bus bus(bus_config);
    bus::Mirror mirror(bus, mirror_config);
    spdlog::info("mirroring {} channel(s) at <= {} Hz each onto {}", mirror.channels().size(),
                 mirror_config.max_rate_hz, bus_config.lcm_training_url);
    {
      const ServiceNotifier notifier("mirroring " + std::to_string(mirror.channels().size()) + " channel(s)",
                                     [&](int64_t max_age_us) { return mirror.heartbeat().age_us() < max_age_us; });
      WaitForTerminationSignal();
    }
    for (const auto& name : mirror.channels()) {
      const auto s = mirror.Stats(name);
      spdlog::info("{}: received {} forwarded {} skipped {} errors {} too large {}", name, s.received, s.forwarded,
                   s.skipped, s.errors, s.too_large);
    }
  });
}
