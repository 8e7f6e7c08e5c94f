#include "core/transition.h"

namespace ddpgfd::core {

namespace {

template <typename T, typename Column>
void SetScalar(Column& column, int i, T value) {
  column[static_cast<typename Column::size_type>(i)] = static_cast<typename Column::value_type>(value);
}
template <typename T>
void SetScalar(nn::Vector& column, int i, T value) {
  column[i] = static_cast<float>(value);
}

template <typename T, typename Column>
T GetScalar(const Column& column, int i) {
  return static_cast<T>(column[static_cast<typename Column::size_type>(i)]);
}
template <typename T>
T GetScalar(const nn::Vector& column, int i) {
  if constexpr (std::is_same_v<T, bool>) {
    return column[i] > 0.5f;
  } else {
    return static_cast<T>(column[i]);
  }
}

template <typename Column>
void CopyScalar(const Column& from, int j, Column& to, int i) {
  to[static_cast<typename Column::size_type>(i)] = from[static_cast<typename Column::size_type>(j)];
}
inline void CopyScalar(const nn::Vector& from, int j, nn::Vector& to, int i) { to[i] = from[j]; }

Eigen::Map<const nn::Vector> AsVector(const std::vector<float>& v) {
  return {v.data(), static_cast<Eigen::Index>(v.size())};
}

}  // namespace

void TransitionBatch::Resize(int obs_dim, int act_dim, int batch) {
#define DDPGFD_RESIZE_OBS(name) name.resize(obs_dim, batch);
  DDPGFD_TRANSITION_OBS_FIELDS(DDPGFD_RESIZE_OBS)
#undef DDPGFD_RESIZE_OBS
  a.resize(act_dim, batch);
#define DDPGFD_RESIZE_SCALAR(name, type) (name).resize(static_cast<decltype((name).size())>(batch));
  DDPGFD_TRANSITION_SCALAR_FIELDS(DDPGFD_RESIZE_SCALAR)
#undef DDPGFD_RESIZE_SCALAR
  weight.resize(batch);
}

void TransitionBatch::Set(int i, const Transition& t) {
#define DDPGFD_SET_OBS(name) name.col(i) = AsVector(t.name);
  DDPGFD_TRANSITION_OBS_FIELDS(DDPGFD_SET_OBS)
#undef DDPGFD_SET_OBS
  a.col(i) = AsVector(t.a);
#define DDPGFD_SET_SCALAR(name, type) SetScalar<type>(name, i, t.name);
  DDPGFD_TRANSITION_SCALAR_FIELDS(DDPGFD_SET_SCALAR)
#undef DDPGFD_SET_SCALAR
  weight[i] = 1.0f;
}

void TransitionBatch::Get(int i, Transition* t) const {
#define DDPGFD_GET_OBS(name) t->name.assign((name).col(i).data(), (name).col(i).data() + (name).rows());
  DDPGFD_TRANSITION_OBS_FIELDS(DDPGFD_GET_OBS)
#undef DDPGFD_GET_OBS
  t->a.assign(a.col(i).data(), a.col(i).data() + a.rows());
#define DDPGFD_GET_SCALAR(name, type) t->name = GetScalar<type>(name, i);
  DDPGFD_TRANSITION_SCALAR_FIELDS(DDPGFD_GET_SCALAR)
#undef DDPGFD_GET_SCALAR
}

void TransitionBatch::CopyColumn(const TransitionBatch& from, int j, int i) {
#define DDPGFD_COPY_OBS(name) name.col(i) = from.name.col(j);
  DDPGFD_TRANSITION_OBS_FIELDS(DDPGFD_COPY_OBS)
#undef DDPGFD_COPY_OBS
  a.col(i) = from.a.col(j);
#define DDPGFD_COPY_SCALAR(name, type) CopyScalar(from.name, j, name, i);
  DDPGFD_TRANSITION_SCALAR_FIELDS(DDPGFD_COPY_SCALAR)
#undef DDPGFD_COPY_SCALAR
}

}  // namespace ddpgfd::core
