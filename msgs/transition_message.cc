#include "msgs/transition_message.h"

#include <cmath>
#include <string>

namespace ddpgfd::msgs {

bool AllFinite(const std::vector<float>& values) {
  for (float x : values) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

Status TransitionFromMessage(const ddpgfd_msgs::transition_t& m, int obs_dim, int act_dim, core::Transition* out) {
  if (m.obs_dim != obs_dim || m.act_dim != act_dim) {
    return Status::Invalid("sizes " + std::to_string(m.obs_dim) + "/" + std::to_string(m.act_dim) + " where " +
                           std::to_string(obs_dim) + "/" + std::to_string(act_dim) + " are expected");
  }
  if (!AllFinite(m.s) || !AllFinite(m.a) || !AllFinite(m.s_next) || !AllFinite(m.s_n) || !std::isfinite(m.r) ||
      !std::isfinite(m.n_step_return) || !std::isfinite(m.gamma_n) || !std::isfinite(m.gamma)) {
    return Status::Invalid("a non-finite value");
  }
  if (m.n < 1 || m.n > m.n_step) return Status::Invalid("n outside [1, n_step]");
  if (!(m.gamma >= 0.0f && m.gamma <= 1.0f)) return Status::Invalid("gamma outside [0, 1]");
  // gamma_n is what the target uses; it must be the gamma^n it claims to be.
  const double expected = std::pow(static_cast<double>(m.gamma), m.n);
  if (std::abs(static_cast<double>(m.gamma_n) - expected) > 1e-5 * std::max(1.0, expected)) {
    return Status::Invalid("gamma_n is not gamma^n");
  }
  core::Transition& t = *out;
#define DDPGFD_FROM_MESSAGE_OBS(name) t.name = m.name;
  DDPGFD_TRANSITION_OBS_FIELDS(DDPGFD_FROM_MESSAGE_OBS)
#undef DDPGFD_FROM_MESSAGE_OBS
  t.a = m.a;
#define DDPGFD_FROM_MESSAGE_SCALAR(name, type) t.name = static_cast<type>(m.name);
  DDPGFD_TRANSITION_SCALAR_FIELDS(DDPGFD_FROM_MESSAGE_SCALAR)
#undef DDPGFD_FROM_MESSAGE_SCALAR
  return Status::Ok();
}

Status TransitionsFromBatch(const ddpgfd_msgs::transition_batch_t& batch, int obs_dim, int act_dim,
                            std::vector<core::Transition>* out) {
  if (batch.num_transitions < 0 || static_cast<size_t>(batch.num_transitions) != batch.transitions.size()) {
    return Status::Invalid("num_transitions disagrees with the array");
  }
  out->resize(batch.transitions.size());
  for (size_t i = 0; i < batch.transitions.size(); ++i) {
    if (Status s = TransitionFromMessage(batch.transitions[i], obs_dim, act_dim, &(*out)[i]); !s.ok()) {
      return s.WithContext("transition " + std::to_string(i) + ": ");
    }
  }
  return Status::Ok();
}

ddpgfd_msgs::transition_t TransitionToMessage(const core::Transition& t, float shaped_r) {
  ddpgfd_msgs::transition_t m{};
  m.obs_dim = static_cast<int32_t>(t.s.size());
  m.act_dim = static_cast<int32_t>(t.a.size());
#define DDPGFD_TO_MESSAGE_OBS(name) m.name = t.name;
  DDPGFD_TRANSITION_OBS_FIELDS(DDPGFD_TO_MESSAGE_OBS)
#undef DDPGFD_TO_MESSAGE_OBS
  m.a = t.a;
#define DDPGFD_TO_MESSAGE_SCALAR(name, type) m.name = t.name;
  DDPGFD_TRANSITION_SCALAR_FIELDS(DDPGFD_TO_MESSAGE_SCALAR)
#undef DDPGFD_TO_MESSAGE_SCALAR
  m.shaped_r = shaped_r;
  return m;
}

}  // namespace ddpgfd::msgs
