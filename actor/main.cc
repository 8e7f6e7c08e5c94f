// ddpgfd-actor: one environment -- simulated, or the robot through the safety gate -- acting for the learner (or an evaluator).
#include <spdlog/spdlog.h>

#include "actor/actor_service.h"
#include "common/bus/bus.h"
#include "common/process/run_service.h"
#include "common/process/signal_wait.h"
#include "common/process/systemd_notify.h"

int main(int argc, char** argv) {
  using namespace ddpgfd;
  bus::BusConfig bus_config;
  actor::ActorServiceConfig config;
  ConfigRegistry registry;
  bus::RegisterBusConfig(registry, bus_config);
  actor::RegisterActorServiceConfig(registry, config);
  const ServiceSpec spec{"ddpgfd-actor",
                         "An actor: acts with the newest policy weights plus Gaussian noise, streams each "
                         "episode's transitions to ddpgfd-replay until acknowledged, reports episodes; --eval acts "
                         "without noise and sends nothing. --env sim (default) simulates the task in this process; "
                         "--env robot acts on the arm through ddpgfd-safety (ROBOT_STATE in, signed AGENT_COMMAND "
                         "out, the socket from SCENE_STATE; needs --robot.key_file), never waiting for the learner.",
                         [&] { return config.eval ? "evaluator" : "actor"; }};
  return RunService(argc, argv, spec, registry, [&] {
    if (bus_config.dds_role.empty()) bus_config.dds_role = spec.role();  // its DDS Security certificate
    bus::Bus bus(bus_config);
    actor::ActorService service(bus, config);
    {
      const ServiceNotifier notifier(spec.role() + " " + std::to_string(config.actor_id) + " acting",
                                     [&](int64_t max_age_us) { return service.heartbeat().age_us() < max_age_us; });
      RunUntilTerminationSignal([&] { service.Run(); }, [&] { service.Stop(); });
    }
    spdlog::info("stopped after {} env steps, {} episodes ({} successes), {} aborted episodes, {} batches, weights "
                 "version {}, {} unacknowledged batches dropped over max_unacked_mb, {} weights/acks refused",
                 service.env_steps(), service.episodes(), service.successes(), service.aborted_episodes(),
                 service.batches_sent(), service.policy_version(), service.dropped_batches(),
                 service.refused_messages());
    service.WriteSummary();
  });
}
