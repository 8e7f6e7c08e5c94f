#include "actor/transition_message.h"

#include <cmath>

namespace ddpgfd::actor {

namespace {

bool AllFinite(const std::vector<float>& v) {
  for (float x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

std::string TransitionFromMessage(const ddpgfd_msgs::transition_t& m, int obs_dim, int act_dim,
                                  replay::Transition* out) {
  if (m.obs_dim != obs_dim || m.act_dim != act_dim) {
    return "sizes " + std::to_string(m.obs_dim) + "/" + std::to_string(m.act_dim) + " where " +
           std::to_string(obs_dim) + "/" + std::to_string(act_dim) + " are expected";
  }
  if (!AllFinite(m.s) || !AllFinite(m.a) || !AllFinite(m.s_next) || !AllFinite(m.s_n) || !std::isfinite(m.r) ||
      !std::isfinite(m.n_step_return) || !std::isfinite(m.gamma_n)) {
    return "a non-finite value";
  }
  if (m.n < 1) return "n < 1";
  if (!(m.gamma_n >= 0.0f && m.gamma_n <= 1.0f)) return "gamma_n outside [0, 1]";
  replay::Transition& t = *out;
  t.s = m.s;
  t.a = m.a;
  t.s_next = m.s_next;
  t.s_n = m.s_n;
  t.r = m.r;
  t.done = m.done;
  t.n = m.n;
  t.n_step_return = m.n_step_return;
  t.gamma_n = m.gamma_n;
  t.n_step_done = m.n_step_done;
  t.is_demo = m.is_demo;
  t.policy_version = m.policy_version;
  t.episode_step = m.episode_step;
  return "";
}

ddpgfd_msgs::transition_t TransitionToMessage(const replay::Transition& t, float shaped_r) {
  ddpgfd_msgs::transition_t m{};
  m.obs_dim = static_cast<int32_t>(t.s.size());
  m.act_dim = static_cast<int32_t>(t.a.size());
  m.episode_step = t.episode_step;
  m.s = t.s;
  m.a = t.a;
  m.r = t.r;
  m.shaped_r = shaped_r;
  m.s_next = t.s_next;
  m.done = t.done;
  m.n = t.n;
  m.n_step_return = t.n_step_return;
  m.s_n = t.s_n;
  m.gamma_n = t.gamma_n;
  m.n_step_done = t.n_step_done;
  m.is_demo = t.is_demo;
  m.policy_version = t.policy_version;
  return m;
}

}  // namespace ddpgfd::actor
