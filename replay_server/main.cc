// ddpgfd-replay: the standalone prioritized-replay server.
#include <spdlog/spdlog.h>

#include "common/bus/bus.h"
#include "common/process/run_service.h"
#include "common/process/signal_wait.h"
#include "common/process/systemd_notify.h"
#include "replay_server/replay_service.h"

int main(int argc, char** argv) {
  using namespace ddpgfd;
  bus::BusConfig bus_config;
  replay::ReplayServiceConfig config;
  ConfigRegistry registry;
  bus::RegisterBusConfig(registry, bus_config);
  replay::RegisterReplayServiceConfig(registry, config);
  const ServiceSpec spec{"ddpgfd-replay",
                         "The prioritized replay server: loads demonstration logs, ingests actors' transitions over "
                         "DDS (acknowledged once logged), answers learners' sample requests and priority updates, "
                         "holds the replay ratio, persists what it holds.",
                         [] { return "replay"; }};
  return RunService(argc, argv, spec, registry, [&] {
    if (bus_config.dds_role.empty()) bus_config.dds_role = spec.role();  // its DDS Security certificate
    bus::Bus bus(bus_config);
    replay::ReplayService service(bus, config);
    spdlog::info("serving: {} items ({} demonstrations)", service.size(), service.num_demos());
    {
      const ServiceNotifier notifier(
          "serving: " + std::to_string(service.size()) + " items (" + std::to_string(service.num_demos()) + " demonstrations)",
          [&](int64_t max_age_us) { return service.LoopsAlive(max_age_us); });
      WaitForTerminationSignal();
    }
    const auto c = service.counters();
    spdlog::info("stopping: stored {} batches ({} transitions), {} duplicates, {} refused ({} with another n or "
                 "gamma), {} responses, {} sample requests refused (over max_pending_requests), {} log syncs "
                 "({} failed)",
                 c.batches_stored, c.transitions_stored, c.duplicate_batches, c.rejected_batches, c.mismatched_batches,
                 c.responses, c.refused_requests, c.log_syncs, c.sync_failures);
  });
}
