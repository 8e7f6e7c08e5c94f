#include "core/policy.h"

#include <exception>

#include "common/error.h"
#include "nn/param_file.h"

namespace ddpgfd::core {

void Policy::Act(const std::vector<float>& obs, std::vector<float>& action, nn::MlpWorkspace& ws) const {
  std::vector<float> x = normalizer.Applied(obs);
  const nn::Matrix& out = actor.Forward(Eigen::Map<const nn::Matrix>(x.data(), static_cast<Eigen::Index>(x.size()), 1), ws);
  action.assign(out.data(), out.data() + out.size());
}

Policy LoadPolicyFile(const std::string& path, int obs_dim, int act_dim) {
  std::vector<nn::LoadedNetwork> loaded;
  try {
    loaded = nn::LoadNetworks(path);
  } catch (const std::exception& e) {
    throw StartupError("policy file " + path + ": " + e.what());
  }
  Policy policy;
  bool have_normalizer = false, have_actor = false;
  for (const auto& n : loaded) {
    if (n.name == "normalizer") {
      auto normalizer = ObservationNormalizer::FromNetwork(n.network);
      if (!normalizer.ok()) throw StartupError("policy file " + path + ": " + normalizer.status().message());
      policy.normalizer = std::move(normalizer).value();
      have_normalizer = true;
    }
    if (n.name == "actor") {
      policy.actor = n.network;
      have_actor = true;
    }
  }
  if (!have_normalizer || !have_actor) throw StartupError("policy file " + path + ": needs networks 'normalizer' and 'actor'");
  if (policy.actor.spec().sizes.front() != obs_dim || policy.actor.spec().sizes.back() != act_dim ||
      policy.normalizer.mean().size() != static_cast<size_t>(obs_dim)) {
    throw StartupError("policy file " + path + ": its networks do not fit the task (observation " + std::to_string(obs_dim) +
                       ", action " + std::to_string(act_dim) + ")");
  }
  policy.version = 0;
  return policy;
}

}  // namespace ddpgfd::core
