// ddpgfd-learner: the DDPGfD learner as a process. It links no simulator:
// network sizes come from the replay server (or flags), the observation
// normaliser from a network file (ddpgfd normalizer writes one).
#include <spdlog/spdlog.h>

#include "common/bus/bus.h"
#include "common/error.h"
#include "common/process/run_service.h"
#include "common/process/signal_wait.h"
#include "common/process/systemd_notify.h"
#include "learner/ddpgfd_config.h"
#include "learner/learner_service.h"
#include "learner/replay_sizes.h"
#include "nn/compute_runtime.h"
#include "nn/param_file.h"

namespace {

using namespace ddpgfd;

core::ObservationNormalizer LoadNormalizer(const std::string& path, int obs_dim) {
  if (path.empty()) {
    spdlog::warn("no --normalizer: observations reach the networks unscaled");
    return core::ObservationNormalizer::Identity(obs_dim);
  }
  for (const auto& n : nn::LoadNetworks(path)) {  // throws StartupError naming the file
    if (n.name != "normalizer") continue;
    auto normalizer = core::ObservationNormalizer::FromNetwork(n.network);
    if (!normalizer.ok()) throw StartupError("--normalizer: " + path + ": " + normalizer.status().message());
    if (static_cast<int>(normalizer->mean().size()) != obs_dim) {
      throw StartupError("--normalizer: " + path + " is for " + std::to_string(normalizer->mean().size()) +
                         " observation dimensions, the replay holds " + std::to_string(obs_dim));
    }
    return std::move(normalizer).value();
  }
  throw StartupError("--normalizer: " + path + " holds no network named 'normalizer'");
}

}  // namespace

int main(int argc, char** argv) {
  bus::BusConfig bus_config;
  learner::LearnerServiceConfig config;
  learner::DdpgfdConfig learner_config;
  std::string normalizer_path;
  std::vector<int32_t> hidden{64, 64};
  int32_t obs_dim = 0, act_dim = 0;
  int64_t seed = 1;
  double replay_wait_s = 300.0;
  ConfigRegistry registry;
  bus::RegisterBusConfig(registry, bus_config);
  learner::RegisterLearnerServiceConfig(registry, config);
  learner::RegisterDdpgfdConfig(registry, learner_config);
  registry.Add("obs_dim", &obs_dim, "observation size (0: ask the replay server)");
  registry.Add("act_dim", &act_dim, "action size (0: ask the replay server)");
  registry.Add("replay_wait_s", &replay_wait_s, "seconds to wait for the replay server's sizes at start");
  registry.Add("normalizer", &normalizer_path,
               "network file holding the observation normaliser ('normalizer': ddpgfd normalizer, policy.nn); "
               "empty: none");
  registry.Add("hidden", &hidden, "hidden layer widths of actor and critic");
  registry.Add("seed", &seed, "seed of the network initialisation");
  registry.AddEnum("reward", &learner_config.reward, core::RewardKindNames(),
                   "the reward the replay's transitions carry (bounds learner.target_clip)");
  const ServiceSpec spec{"ddpgfd-learner",
                         "The DDPGfD learner: pre-trains on demonstrations, then learns from prioritized minibatches "
                         "it requests from ddpgfd-replay, sends priorities back, publishes versioned policy weights, "
                         "checkpoints and resumes.",
                         [] { return "learner"; }};
  return RunService(argc, argv, spec, registry, [&] {
    nn::InitComputeRuntime();
    if (bus_config.dds_role.empty()) bus_config.dds_role = spec.role();  // its DDS Security certificate
    bus::Bus bus(bus_config);
    if (obs_dim == 0 || act_dim == 0) {
      bool stopped = false;
      const auto sizes = learner::AskReplayForSizes(bus, config.learner_id, replay_wait_s, &stopped);
      if (stopped) return;
      if (!sizes) {
        throw StartupError("no replay server answered within replay_wait_s (" + std::to_string(replay_wait_s) +
                           " s); give --obs_dim and --act_dim or start ddpgfd-replay");
      }
      obs_dim = sizes->obs_dim;
      act_dim = sizes->act_dim;
      spdlog::info("sizes from the replay server: obs {} act {}", obs_dim, act_dim);
    }
    learner_config.obs_dim = obs_dim;
    learner_config.act_dim = act_dim;
    learner_config.seed = static_cast<uint64_t>(seed);
    learner_config.actor_hidden.assign(hidden.begin(), hidden.end());
    learner_config.critic_hidden = learner_config.actor_hidden;
    learner::LearnerService service(bus, config, learner_config, LoadNormalizer(normalizer_path, obs_dim));
    // Stops on a signal, or when Run ends by itself (max_updates).
    {
      const ServiceNotifier notifier("learning (obs " + std::to_string(obs_dim) + ", act " + std::to_string(act_dim) + ")",
                                     [&](int64_t max_age_us) { return service.heartbeat().age_us() < max_age_us; });
      RunUntilTerminationSignal([&] { service.Run(); }, [&] { service.Stop(); });
    }
    spdlog::info("stopped at update {}, weights version {}", service.updates(), service.policy_version());
  });
}
