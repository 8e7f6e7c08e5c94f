// ddpgfd-learner: the DDPGfD learner as a process.
#include <spdlog/spdlog.h>

#include "common/bus/bus.h"
#include "common/error.h"
#include "common/logging.h"
#include "learner/learner_service.h"
#include "nn/compute_runtime.h"
#include "sim/environment.h"
#include "sim/observation_samples.h"
#include "tools/signal_wait.h"

int main(int argc, char** argv) {
  using namespace ddpgfd;
  BlockTerminationSignals();
  bus::BusConfig bus_config;
  learner::LearnerServiceConfig config;
  learner::DdpgfdConfig learner_config;
  std::string task = "slot", log_level = "info";
  std::vector<std::string> hidden{"64", "64"};
  int64_t seed = 1;
  int32_t threads = 1;
  ConfigRegistry registry;
  bus::RegisterBusConfig(registry, bus_config);
  learner::RegisterLearnerServiceConfig(registry, config);
  learner::RegisterDdpgfdConfig(registry, learner_config);
  registry.Add("task", &task, "task the actors run (sizes and the observation normaliser): slot, peg, drive, clip, cable");
  registry.Add("hidden", &hidden, "hidden layer widths of actor and critic");
  registry.Add("seed", &seed, "seed of the network initialisation");
  registry.Add("threads", &threads, "threads for the network products");
  registry.Add("log_level", &log_level, "trace|debug|info|warn|error");
  CLI::App app{"The DDPGfD learner: pre-trains on demonstrations, then learns from prioritized minibatches it "
               "requests from ddpgfd-replay, sends priorities back, publishes versioned policy weights, "
               "checkpoints and resumes. Exit codes: 0 clean stop, 2 bad config or start-up failure."};
  app.name("ddpgfd-learner");
  if (auto code = ParseCommandLine(app, registry, argc, argv)) return *code;
  try {
    SetupLogging("learner", log_level);
    nn::InitComputeRuntime();
    nn::SetComputeThreads(threads);
    spdlog::info("effective config:\n{}", registry.Dump());
    auto env = sim::MakeEnvironment(task);
    learner_config.obs_dim = env->obs_dim();
    learner_config.act_dim = env->act_dim();
    learner_config.seed = static_cast<uint64_t>(seed);
    learner_config.actor_hidden.clear();
    for (const auto& h : hidden) {
      try {
        learner_config.actor_hidden.push_back(std::stoi(h));
      } catch (const std::exception&) {
        throw StartupError("--hidden: '" + h + "' is not a layer width");
      }
    }
    learner_config.critic_hidden = learner_config.actor_hidden;
    auto normalizer = learner::ObservationNormalizer::FromSamples(sim::RandomActionObservations(*env));
    bus::Bus bus(bus_config);
    learner::LearnerService service(bus, config, learner_config, std::move(normalizer));
    // Stops on a signal, or when Run ends by itself (max_updates).
    RunUntilTerminationSignal([&] { service.Run(); }, [&] { service.Stop(); });
    spdlog::info("stopped at update {}, weights version {}", service.updates(), service.policy_version());
  } catch (const StartupError& e) {
    spdlog::critical("{}", e.what());
    return 2;
  }
  return 0;
}
