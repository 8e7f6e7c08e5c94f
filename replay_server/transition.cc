#include "replay_server/transition.h"

namespace ddpgfd::replay {

void TransitionBatch::Resize(int obs_dim, int act_dim, int batch) {
  s.resize(obs_dim, batch);
  s_next.resize(obs_dim, batch);
  s_n.resize(obs_dim, batch);
  a.resize(act_dim, batch);
  for (nn::Vector* v : {&r, &n_step_return, &gamma_n, &done, &n_step_done, &is_demo, &weight}) v->resize(batch);
}

void TransitionBatch::Set(int i, const Transition& t) {
  s.col(i) = Eigen::Map<const nn::Vector>(t.s.data(), static_cast<Eigen::Index>(t.s.size()));
  a.col(i) = Eigen::Map<const nn::Vector>(t.a.data(), static_cast<Eigen::Index>(t.a.size()));
  s_next.col(i) = Eigen::Map<const nn::Vector>(t.s_next.data(), static_cast<Eigen::Index>(t.s_next.size()));
  s_n.col(i) = Eigen::Map<const nn::Vector>(t.s_n.data(), static_cast<Eigen::Index>(t.s_n.size()));
  r[i] = t.r;
  n_step_return[i] = t.n_step_return;
  gamma_n[i] = t.gamma_n;
  done[i] = t.done ? 1.0f : 0.0f;
  n_step_done[i] = t.n_step_done ? 1.0f : 0.0f;
  is_demo[i] = t.is_demo ? 1.0f : 0.0f;
  weight[i] = 1.0f;
}

}  // namespace ddpgfd::replay
