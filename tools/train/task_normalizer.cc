#include "tools/train/task_normalizer.h"

#include "nn/param_file.h"
#include "sim/environment.h"
#include "sim/observation_samples.h"

namespace ddpgfd::train {

core::ObservationNormalizer TaskNormalizer(const std::string& task) {
  auto env = sim::MakeEnvironment(task);
  return core::ObservationNormalizer::FromSamples(sim::RandomActionObservations(*env));
}

void WriteNormalizer(const std::string& path, const core::ObservationNormalizer& normalizer) {
  const nn::Mlp network = normalizer.AsNetwork();
  nn::SaveNetworks(path, {{"normalizer", &network, nullptr}});
}

}  // namespace ddpgfd::train
