#include "msgs/policy_weights.h"

#include <cmath>

#include "common/time.h"

namespace ddpgfd::msgs {

ddpgfd_msgs::policy_weights_t ToWeightsMessage(const nn::Mlp& actor, const core::ObservationNormalizer& normalizer,
                                               int64_t version, int64_t learner_step) {
  const nn::MlpSpec& spec = actor.spec();
  ddpgfd_msgs::policy_weights_t m{};
  m.utime = NowUtime();
  m.version = version;
  m.learner_step = learner_step;
  m.obs_dim = spec.input_size();
  m.act_dim = spec.output_size();
  m.obs_mean = normalizer.mean();
  m.obs_inv_std = normalizer.inv_std();
  m.obs_clip = core::ObservationNormalizer::kClip;
  m.num_layers = spec.num_layers();
  for (int l = 0; l < spec.num_layers(); ++l) {
    m.layer_inputs.push_back(spec.sizes[static_cast<size_t>(l)]);
    m.layer_outputs.push_back(spec.sizes[static_cast<size_t>(l) + 1]);
    const nn::Activation act = l + 1 == spec.num_layers() ? spec.output : nn::Activation::kRelu;
    m.layer_activation.push_back(static_cast<int8_t>(act));
  }
  m.values.assign(actor.params().data(), actor.params().data() + actor.params().size());
  m.num_values = static_cast<int32_t>(m.values.size());
  return m;
}

Status FromWeightsMessage(const ddpgfd_msgs::policy_weights_t& m, int expected_obs_dim, int expected_act_dim,
                          core::Policy* out) {
  if (m.obs_dim != expected_obs_dim || m.act_dim != expected_act_dim) {
    return Status::Invalid("weights for " + std::to_string(m.obs_dim) + "/" + std::to_string(m.act_dim) + " where " +
                           std::to_string(expected_obs_dim) + "/" + std::to_string(expected_act_dim) + " are expected");
  }
  if (m.num_layers < 1) return Status::Invalid("no layers");
  if (m.obs_clip != core::ObservationNormalizer::kClip) return Status::Invalid("an observation clip this actor does not apply");
  nn::MlpSpec spec;
  spec.sizes.push_back(m.obs_dim);
  for (int l = 0; l < m.num_layers; ++l) {
    const auto i = static_cast<size_t>(l);
    if (m.layer_inputs[i] != spec.sizes.back() || m.layer_outputs[i] < 1) return Status::Invalid("layer sizes do not chain");
    const bool last = l + 1 == m.num_layers;
    const int8_t act = m.layer_activation[i];
    if (!last && act != static_cast<int8_t>(nn::Activation::kRelu)) return Status::Invalid("hidden layers must be ReLU");
    if (last && act != static_cast<int8_t>(nn::Activation::kLinear) && act != static_cast<int8_t>(nn::Activation::kRelu) &&
        act != static_cast<int8_t>(nn::Activation::kTanh)) {
      return Status::Invalid("unknown output activation");
    }
    if (last) spec.output = static_cast<nn::Activation>(act);
    spec.sizes.push_back(m.layer_outputs[i]);
  }
  if (spec.sizes.back() != m.act_dim) return Status::Invalid("last layer is not act_dim wide");
  if (spec.num_params() != m.num_values) return Status::Invalid("value count does not match the layer sizes");
  for (float v : m.values) {
    if (!std::isfinite(v)) return Status::Invalid("a non-finite weight");
  }
  auto normalizer = core::ObservationNormalizer::FromMeanInvStd(m.obs_mean, m.obs_inv_std);
  if (!normalizer.ok()) return normalizer.status();
  core::Policy p;
  p.normalizer = std::move(normalizer).value();
  p.actor = nn::Mlp(spec, 0);
  for (int64_t i = 0; i < m.num_values; ++i) p.actor.params()[i] = m.values[static_cast<size_t>(i)];
  p.version = m.version;
  *out = std::move(p);
  return Status::Ok();
}

}  // namespace ddpgfd::msgs
