#include "robot_driver/mujoco_twin.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cstddef>
#include <cmath>
#include <sstream>

#include "common/error.h"
#include "sim/insertion_task.h"
#include "sim/mujoco_model.h"

namespace ddpgfd::robot_driver {

namespace {
constexpr int kArm = sim::InsertionEnv::kArmDofs;
static_assert(kArm == kJoints);
// Damping of the flange least squares: far below J J^T's eigenvalues away
// from singular poses (its smallest there are ~1e-2), so it biases nothing
// but keeps the solve defined at a singularity.
constexpr double kLambda = 1e-9;
}  // namespace

void TwinConfig::Validate() const {
  if (!sim::IsInsertionTask(task)) throw StartupError("twin.task: '" + task + "' is not peg | drive | clip | cable");
  if (seed < 0) throw StartupError("twin.seed: must be >= 0");
  if (max_catchup_steps < 1 || max_catchup_steps > 100) throw StartupError("twin.max_catchup_steps: use 1..100");
  if (!(resync_after_s >= 0.01 && resync_after_s <= 10.0)) throw StartupError("twin.resync_after_s: use [0.01, 10]");
  if (!(push_at_s >= 0.0) || !std::isfinite(push_at_s)) throw StartupError("twin.push_at_s: must be >= 0 (0: never)");
  if (!(push_duration_s > 0.0) || !std::isfinite(push_duration_s)) throw StartupError("twin.push_duration_s: must be > 0");
  if (push_force.size() != 3 ||
      !std::all_of(push_force.begin(), push_force.end(), [](double f) { return std::isfinite(f) && std::abs(f) <= 1000.0; })) {
    throw StartupError("twin.push_force: three numbers (N, world x y z), finite, at most 1000 per axis");
  }
}

MujocoTwin::MujocoTwin(TwinConfig config) : config_(std::move(config)) { config_.Validate(); }

MujocoTwin::~MujocoTwin() { Close(); }

void MujocoTwin::Open() {
  const sim::InsertionTaskSpec& spec = sim::GetInsertionTask(config_.task);
  env_ = std::make_unique<sim::InsertionEnv>(spec, config_.models_dir.empty() ? sim::ModelsDir() : config_.models_dir);
  env_->SetPhysicsTimestep(kDt);
  // The task's home pose (plus the seed's noise) at rest, the socket placed as Reset places it.
  env_->ResetScene(static_cast<uint64_t>(config_.seed));
  const mjModel* m = env_->model();
  flange_body_ = mj_name2id(m, mjOBJ_BODY, "flange");
  base_body_ = mj_name2id(m, mjOBJ_BODY, "base");
  if (flange_body_ < 0 || base_body_ < 0) throw StartupError("twin: the arm model has no 'flange' or 'base' body");
  for (int j = 0; j < kArm; ++j) {
    if (m->jnt_dofadr[j] != j) throw StartupError("twin: the arm's joints must be the model's first 7 dofs");
  }
  contact_force_.assign(static_cast<size_t>(std::max(1, m->njmax)), 0.0);
  qfrc_.assign(static_cast<size_t>(m->nv), 0.0);
  jacp_.assign(3 * static_cast<size_t>(m->nv), 0.0);
  jacr_.assign(3 * static_cast<size_t>(m->nv), 0.0);
  command_.fill(0.0);
  time0_ = env_->data()->time;
  {
    const auto pose = env_->socket_pose();
    scene_now_ = ScenePose{pose.pos, pose.quat, 0, 0};
    scene_.Publish(scene_now_);
  }
  warnings_seen_ = 0;
  fault_ = false;
  clock_started_ = false;
  open_ = true;
}

double MujocoTwin::twin_time_s() const { return env_ ? env_->data()->time - time0_ : 0.0; }

void MujocoTwin::StepOnce() {
  mjData* d = env_->mutable_data();
  const int plug = env_->plug_body();
  // The push hook: xfrc_applied acts at the body's centre of mass.
  const double t = d->time - time0_;
  const bool push = config_.push_at_s > 0.0 && t >= config_.push_at_s && t < config_.push_at_s + config_.push_duration_s;
  for (int i = 0; i < 3; ++i) {
    d->xfrc_applied[6 * plug + i] = push ? config_.push_force[static_cast<size_t>(i)] : 0.0;
  }
  env_->StepPhysicsOnce(command_);
  Add(counters_.steps, 1);
}

bool MujocoTwin::PhysicsBroken() {
  const mjModel* m = env_->model();
  const mjData* d = env_->data();
  // MuJoCo resets mjData itself on a bad acceleration (and warns): the arm
  // would have jumped, so that, like any non-finite state, is a fault.
  const int warnings = d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number +
                       d->warning[mjWARN_BADQACC].number + d->warning[mjWARN_BADCTRL].number;
  const bool warned = warnings != warnings_seen_;
  warnings_seen_ = warnings;
  const bool finite = std::all_of(d->qpos, d->qpos + m->nq, [](double x) { return std::isfinite(x); }) &&
                      std::all_of(d->qvel, d->qvel + m->nv, [](double x) { return std::isfinite(x); });
  return warned || !finite;
}

bool MujocoTwin::Read(int64_t now_ns, RobotReading* out) {
  if (!open_) return false;
  if (!clock_started_) {
    synced_ns_ = now_ns;
    clock_started_ = true;
  }
  // Rounded, not floored: a tick woken a little early or late after the
  // previous one still owes one step, not alternately zero and two.
  int64_t owed = std::max<int64_t>(0, (now_ns - synced_ns_ + kDtNs / 2) / kDtNs);
  if (now_ns - synced_ns_ > static_cast<int64_t>(std::llround(config_.resync_after_s * 1e9))) {
    // Too far behind to catch up without a visible jump: drop the backlog,
    // keep this tick's step.
    Add(counters_.resyncs, 1);
    Add(counters_.dropped_steps, owed - 1);
    synced_ns_ = now_ns - kDtNs;
    owed = 1;
  }
  ApplySceneRequest();
  const int64_t steps = std::min<int64_t>(owed, config_.max_catchup_steps);
  for (int64_t k = 0; k < steps; ++k) StepOnce();
  synced_ns_ += steps * kDtNs;
  if (steps > 1) Add(counters_.catchup_steps, steps - 1);
  if (!fault_ && PhysicsBroken()) {
    fault_ = true;
    Add(counters_.faults, 1);
  }

  const mjModel* m = env_->model();
  const mjData* d = env_->data();
  for (int j = 0; j < kArm; ++j) {
    const auto i = static_cast<size_t>(j);
    out->q[i] = d->qpos[m->jnt_qposadr[j]];
    out->qd[i] = d->qvel[j];
    // The servos' forces: what sim/'s observation calls joint torques (the
    // robot actor builds the same observation from this message).
    out->tau[i] = d->actuator_force[j];
  }
  ComputeExternal(out);
  out->fault = fault_;
  return true;
}

void MujocoTwin::ComputeExternal(RobotReading* out) {
  const mjModel* m = env_->model();
  mjData* d = env_->mutable_data();
  // (a) Contacts: J^T f over the contact rows of the constraint force only.
  for (int r = 0; r < d->nefc; ++r) {
    const bool contact = d->efc_type[r] == mjCNSTR_CONTACT_FRICTIONLESS || d->efc_type[r] == mjCNSTR_CONTACT_PYRAMIDAL ||
                         d->efc_type[r] == mjCNSTR_CONTACT_ELLIPTIC;
    contact_force_[static_cast<size_t>(r)] = contact ? d->efc_force[r] : 0.0;
  }
  if (d->nefc > 0) {
    mj_mulJacTVec(m, d, qfrc_.data(), contact_force_.data());
  } else {
    std::fill(qfrc_.begin(), qfrc_.end(), 0.0);
  }
  // (b) Applied Cartesian wrenches, at each body's centre of mass as MuJoCo applies them.
  for (int b = 1; b < m->nbody; ++b) {
    const double* w = d->xfrc_applied + ptrdiff_t{6} * b;
    if (std::any_of(w, w + 6, [](double x) { return x != 0.0; })) {
      mj_applyFT(m, d, w, w + 3, d->xipos + ptrdiff_t{3} * b, b, qfrc_.data());
    }
  }
  Eigen::Matrix<double, kArm, 1> tau;
  for (int j = 0; j < kArm; ++j) {
    tau(j) = qfrc_[static_cast<size_t>(j)];
    out->tau_ext[static_cast<size_t>(j)] = tau(j);
  }
  // f_ext: least squares through the flange Jacobian (world frame, torque
  // about the flange origin), then rotated into the base frame.
  mj_jacBody(m, d, jacp_.data(), jacr_.data(), flange_body_);
  Eigen::Matrix<double, 6, kArm> jac;
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < kArm; ++j) {
      const size_t at = static_cast<size_t>(r) * static_cast<size_t>(m->nv) + static_cast<size_t>(j);
      jac(r, j) = jacp_[at];
      jac(r + 3, j) = jacr_[at];
    }
  }
  const Eigen::Matrix<double, 6, 6> normal = jac * jac.transpose() + kLambda * Eigen::Matrix<double, 6, 6>::Identity();
  const Eigen::Matrix<double, 6, 1> wrench = normal.llt().solve(jac * tau);
  // xmat is row-major world-from-base; base-frame vectors are R^T v.
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> base_rotation(d->xmat + ptrdiff_t{9} * base_body_);
  const Eigen::Vector3d force = base_rotation.transpose() * wrench.head<3>();
  const Eigen::Vector3d torque = base_rotation.transpose() * wrench.tail<3>();
  for (int i = 0; i < 3; ++i) {
    out->f_ext[static_cast<size_t>(i)] = force(i);
    out->f_ext[static_cast<size_t>(i) + 3] = torque(i);
  }
}

void MujocoTwin::Write(const JointArray& qd) {
  for (size_t j = 0; j < qd.size(); ++j) command_[j] = std::isfinite(qd[j]) ? qd[j] : 0.0;
}

bool MujocoTwin::ClearFault() {
  if (!open_) return false;
  if (fault_) {
    // Nothing of a broken simulation can be trusted: start again from the
    // home pose at rest (the twin's equivalent of an operator's recovery).
    env_->ResetScene(static_cast<uint64_t>(config_.seed));
    command_.fill(0.0);
    warnings_seen_ = 0;
    fault_ = false;
  }
  return true;
}

void MujocoTwin::Close() {
  command_.fill(0.0);
  open_ = false;
}

void MujocoTwin::RequestSceneReset(int64_t reset_id, int64_t requester_session_id, uint64_t seed) {
  std::lock_guard<std::mutex> lock(request_mutex_);
  request_pending_ = true;
  request_id_ = reset_id;
  request_session_ = requester_session_id;
  request_seed_ = seed;
}

void MujocoTwin::ApplySceneRequest() {
  // try_lock: the loop never waits for a requester (it tries again next tick).
  std::unique_lock<std::mutex> lock(request_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || !request_pending_) return;
  request_pending_ = false;
  const int64_t id = request_id_, session = request_session_;
  const uint64_t seed = request_seed_;
  lock.unlock();
  if (id == scene_now_.reset_id && session == scene_now_.requester_session_id) {
    scene_.Publish(scene_now_);  // a repeated request: the answer again, the socket stays
    return;
  }
  // Between physics steps, as sim/'s Reset places it; the arm stays where it is.
  env_->PlaceSocket(seed);
  const auto pose = env_->socket_pose();
  scene_now_ = ScenePose{pose.pos, pose.quat, id, session};
  scene_.Publish(scene_now_);
  Add(counters_.scene_resets, 1);
}

bool MujocoTwin::Scene(ScenePose* out) {
  if (scene_.TakeNewest(&scene_read_)) scene_read_valid_ = true;
  if (scene_read_valid_) *out = scene_read_;
  return scene_read_valid_;
}

std::string MujocoTwin::Summary() const {
  std::ostringstream s;
  s << "twin: " << counters_.steps.load(std::memory_order_relaxed) << " physics steps ("
    << counters_.catchup_steps.load(std::memory_order_relaxed) << " catching up), "
    << counters_.resyncs.load(std::memory_order_relaxed) << " re-syncs dropping "
    << counters_.dropped_steps.load(std::memory_order_relaxed) << " steps, "
    << counters_.faults.load(std::memory_order_relaxed) << " physics faults, "
    << counters_.scene_resets.load(std::memory_order_relaxed) << " scene resets";
  return s.str();
}

}  // namespace ddpgfd::robot_driver
