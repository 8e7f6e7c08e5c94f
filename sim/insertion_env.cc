#include "sim/insertion_env.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "common/error.h"

namespace ddpgfd::sim {

namespace {

int Id(const mjModel* m, mjtObj type, const std::string& name, const std::string& task) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw StartupError("sim: task '" + task + "': the model has no " + mju_type2Str(type) + " '" + name + "'");
  return id;
}

double Distance(const double* a, const double* b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

}  // namespace

InsertionEnv::InsertionEnv(const InsertionTaskSpec& spec, const std::string& models_dir)
    : spec_(spec), model_(LoadTaskModel(models_dir, spec.model_file, spec.plug_file)), data_(mj_makeData(model_.get())) {
  const mjModel* m = model_.get();
  if (m->nu != kArmDofs) throw StartupError("sim: task '" + spec_.name + "': expected 7 arm actuators");
  physics_per_control_ = static_cast<int>(std::lround(kControlPeriod / m->opt.timestep));
  socket_body_ = Id(m, mjOBJ_BODY, "socket", spec_.name);
  plug_body_ = Id(m, mjOBJ_BODY, spec_.plug_body, spec_.name);
  // The arm's joints come first (Observe); after them the grasped part's
  // (the clip's prongs; the cable's links, above its plug body) and the
  // socket's, if it had any.
  const auto in_socket = [&](int body) {
    for (int b = body; b > 0; b = m->body_parentid[b]) {
      if (b == socket_body_) return true;
    }
    return false;
  };
  for (int j = kArmDofs; j < m->njnt; ++j) {
    if (m->jnt_type[j] == mjJNT_FREE || in_socket(m->jnt_bodyid[j])) continue;
    const char* name = mj_id2name(m, mjOBJ_JOINT, j);
    plug_joints_.push_back(j);
    plug_joint_names_.push_back(name != nullptr ? name : "joint" + std::to_string(j));
  }
  for (const auto& s : spec_.tips) tips_.push_back(Id(m, mjOBJ_SITE, s, spec_.name));
  for (const auto& s : spec_.goals) goals_.push_back(Id(m, mjOBJ_SITE, s, spec_.name));
  for (const auto& s : spec_.openings) openings_.push_back(Id(m, mjOBJ_SITE, s, spec_.name));
  if (goals_.size() != tips_.size() || openings_.size() != tips_.size() || spec_.w_goal.size() != tips_.size() ||
      spec_.w_open.size() != tips_.size()) {
    throw StartupError("sim: task '" + spec_.name + "': tips, goals, openings and weights differ in number");
  }
  for (int i = 0; i < 3; ++i) socket_pos0_[static_cast<size_t>(i)] = m->body_pos[3 * socket_body_ + i];
  for (int i = 0; i < 4; ++i) socket_quat0_[static_cast<size_t>(i)] = m->body_quat[4 * socket_body_ + i];
}

std::vector<float> InsertionEnv::Reset(uint64_t seed) {
  ResetScene(seed);
  return Observe();
}

void InsertionEnv::ResetScene(uint64_t seed) {
  std::mt19937_64 rng(seed);
  mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  measured_ = false;
  PlaceSocket(rng);
  // The arm: home pose plus joint noise, at rest; the plug's own joints at their reference.
  std::normal_distribution<double> noise(0.0, spec_.home_noise);
  for (int j = 0; j < kArmDofs; ++j) d->qpos[j] = spec_.home_q[static_cast<size_t>(j)] + noise(rng);
  SetPassiveJointsToRest(m, d, kArmDofs);
  mj_forward(m, d);
  steps_ = 0;
}

void InsertionEnv::PlaceSocket(std::mt19937_64& rng) {
  // A uniform offset in x, y and yaw around the model's pose.
  mjModel* m = model_.get();
  std::uniform_real_distribution<double> xy(-spec_.socket_range_xy, spec_.socket_range_xy);
  std::uniform_real_distribution<double> yaw(-spec_.socket_range_yaw, spec_.socket_range_yaw);
  m->body_pos[3 * socket_body_ + 0] = socket_pos0_[0] + xy(rng);
  m->body_pos[3 * socket_body_ + 1] = socket_pos0_[1] + xy(rng);
  m->body_pos[3 * socket_body_ + 2] = socket_pos0_[2];
  const double half = 0.5 * yaw(rng);
  const double turn[4] = {std::cos(half), 0, 0, std::sin(half)};
  mju_mulQuat(m->body_quat + ptrdiff_t{4} * socket_body_, turn, socket_quat0_.data());
}

void InsertionEnv::PlaceSocket(uint64_t seed) {
  std::mt19937_64 rng(seed);
  PlaceSocket(rng);
  mj_kinematics(model_.get(), data_.get());
}

InsertionEnv::SocketPose InsertionEnv::socket_pose() const {
  // The model's pose (what Reset placed, what SetSocketPose set): the socket
  // is fixed to the world, so it is also its pose in mjData after mj_forward.
  SocketPose p;
  for (size_t i = 0; i < 3; ++i) p.pos[i] = model_->body_pos[3 * socket_body_ + static_cast<int>(i)];
  for (size_t i = 0; i < 4; ++i) p.quat[i] = model_->body_quat[4 * socket_body_ + static_cast<int>(i)];
  return p;
}

void InsertionEnv::SetSocketPose(const SocketPose& pose) {
  mjModel* m = model_.get();
  for (size_t i = 0; i < 3; ++i) m->body_pos[3 * socket_body_ + static_cast<int>(i)] = pose.pos[i];
  double quat[4] = {pose.quat[0], pose.quat[1], pose.quat[2], pose.quat[3]};
  mju_normalize4(quat);
  for (size_t i = 0; i < 4; ++i) m->body_quat[4 * socket_body_ + static_cast<int>(i)] = quat[i];
  mj_kinematics(m, data_.get());
}

void InsertionEnv::SetMeasuredArm(const MeasuredArm& arm) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  for (int j = 0; j < kArmDofs; ++j) {
    d->qpos[m->jnt_qposadr[j]] = arm.q[static_cast<size_t>(j)];
    d->qvel[m->jnt_dofadr[j]] = arm.qd[static_cast<size_t>(j)];
  }
  SetPassiveJointsToRest(m, d, kArmDofs);
  mj_kinematics(m, d);
  measured_tau_ = arm.tau;
  measured_ = true;
}

std::vector<float> InsertionEnv::SetArmPose(const std::array<double, kArmDofs>& q) {
  mjData* d = data_.get();
  for (int j = 0; j < kArmDofs; ++j) {
    d->qpos[model_->jnt_qposadr[j]] = q[static_cast<size_t>(j)];
    d->qvel[model_->jnt_dofadr[j]] = 0.0;
  }
  mj_forward(model_.get(), d);
  return Observe();
}

void InsertionEnv::StepPhysics(const std::array<double, kArmDofs>& joint_velocity) {
  for (int k = 0; k < physics_per_control_; ++k) {
    StepPhysicsOnce(joint_velocity);
    if (physics_observer_) physics_observer_();
  }
}

void InsertionEnv::StepPhysicsOnce(const std::array<double, kArmDofs>& joint_velocity) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  for (int j = 0; j < kArmDofs; ++j) d->ctrl[j] = joint_velocity[static_cast<size_t>(j)];
  mj_step1(m, d);
  // Gravity compensation: cancel the bias forces (gravity, Coriolis) on the
  // arm's joints, which include the plug's weight; the plug's own joints stay passive.
  for (int j = 0; j < kArmDofs; ++j) d->qfrc_applied[j] = d->qfrc_bias[j];
  mj_step2(m, d);
}

void InsertionEnv::SetPhysicsTimestep(double seconds) {
  if (!(seconds > 0.0 && seconds <= kControlPeriod)) {
    throw StartupError("sim: physics timestep " + std::to_string(seconds) + " s: use (0, " +
                       std::to_string(kControlPeriod) + "]");
  }
  model_->opt.timestep = seconds;
  physics_per_control_ = static_cast<int>(std::lround(kControlPeriod / seconds));
}

StepResult InsertionEnv::Step(const std::vector<float>& action) {
  std::array<double, kArmDofs> velocity{};
  for (int j = 0; j < kArmDofs; ++j) {
    const float a = j < static_cast<int>(action.size()) && std::isfinite(action[static_cast<size_t>(j)])
                        ? std::clamp(action[static_cast<size_t>(j)], -1.0f, 1.0f)
                        : 0.0f;
    velocity[static_cast<size_t>(j)] = kActionScale * a;
  }
  measured_ = false;
  StepPhysics(velocity);
  ++steps_;
  const Rewards r = ComputeRewards();
  StepResult result;
  result.obs = Observe();
  result.sparse_reward = static_cast<float>(r.sparse);
  result.shaped_reward = static_cast<float>(r.shaped);
  result.success = r.success;
  result.terminated = r.success;
  result.truncated = steps_ >= kMaxSteps;
  return result;
}

InsertionEnv::Rewards InsertionEnv::ComputeRewards() const {
  const mjData* d = data_.get();
  Rewards r;
  double goal = 0, opening_to_goal = 0, to_opening = 0;
  for (size_t i = 0; i < tips_.size(); ++i) {
    const double* x = d->site_xpos + ptrdiff_t{3} * tips_[i];
    const double* g = d->site_xpos + ptrdiff_t{3} * goals_[i];
    const double* o = d->site_xpos + ptrdiff_t{3} * openings_[i];
    goal += spec_.w_goal[i] * Distance(g, x);             // sum W_g |g_i - x_i|
    opening_to_goal += spec_.w_open[i] * Distance(g, o);  // sum W_o |g_i - o_i|
    to_opening += spec_.w_open[i] * Distance(o, x);       // sum W_o |o_i - x_i|
  }
  r.goal_distance = goal;
  r.success = goal < spec_.sparse_eps;
  r.sparse = r.success ? core::kSparseGoalReward : 0.0;
  r.shaped = ShapedReward(spec_, goal, opening_to_goal, to_opening);
  return r;
}

std::array<double, 3> InsertionEnv::TipOffsetFromGoal() const {
  const mjData* d = data_.get();
  std::array<double, 3> world{};
  for (size_t i = 0; i < tips_.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      world[static_cast<size_t>(k)] += d->site_xpos[3 * tips_[i] + k] - d->site_xpos[3 * goals_[i] + k];
    }
  }
  for (double& w : world) w /= static_cast<double>(tips_.size());
  // xmat is row-major and maps the body's frame to the world's: local = xmat^T world.
  const double* r = d->xmat + ptrdiff_t{9} * socket_body_;
  std::array<double, 3> local{};
  for (int k = 0; k < 3; ++k) {
    local[static_cast<size_t>(k)] = r[k] * world[0] + r[3 + k] * world[1] + r[6 + k] * world[2];
  }
  return local;
}

std::vector<double> InsertionEnv::PlugJointPositions() const {
  const mjModel* m = model_.get();
  const double* qpos = data_->qpos;
  std::vector<double> positions;
  positions.reserve(plug_joints_.size());
  for (int j : plug_joints_) {
    const double* q = qpos + m->jnt_qposadr[j];
    switch (m->jnt_type[j]) {
      case mjJNT_HINGE:
      case mjJNT_SLIDE:
        positions.push_back(q[0]);
        break;
      case mjJNT_BALL:  // unit quaternion (w, v): rotated by 2 atan2(|v|, |w|)
        positions.push_back(2.0 * std::atan2(std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), std::abs(q[0])));
        break;
      default:  // free joints are left out in the constructor
        break;
    }
  }
  return positions;
}

std::vector<float> InsertionEnv::Observe() const {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  std::vector<float> obs;
  obs.reserve(kObsDim);
  for (int j = 0; j < kArmDofs; ++j) obs.push_back(static_cast<float>(d->qpos[m->jnt_qposadr[j]]));
  for (int j = 0; j < kArmDofs; ++j) obs.push_back(static_cast<float>(d->qvel[m->jnt_dofadr[j]]));
  for (int j = 0; j < kArmDofs; ++j) {
    obs.push_back(static_cast<float>(measured_ ? measured_tau_[static_cast<size_t>(j)] : d->actuator_force[j]));
  }
  for (int b : {socket_body_, plug_body_}) {
    for (int i = 0; i < 3; ++i) obs.push_back(static_cast<float>(d->xpos[3 * b + i]));
    for (int i = 0; i < 4; ++i) obs.push_back(static_cast<float>(d->xquat[4 * b + i]));
  }
  return obs;
}

}  // namespace ddpgfd::sim
