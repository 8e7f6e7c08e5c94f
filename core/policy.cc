#include "core/policy.h"

namespace ddpgfd::core {

void Policy::Act(const std::vector<float>& obs, std::vector<float>& action, nn::MlpWorkspace& ws) const {
  std::vector<float> x = normalizer.Applied(obs);
  const nn::Matrix& out = actor.Forward(Eigen::Map<const nn::Matrix>(x.data(), static_cast<Eigen::Index>(x.size()), 1), ws);
  action.assign(out.data(), out.data() + out.size());
}

}  // namespace ddpgfd::core
