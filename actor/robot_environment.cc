#include "actor/robot_environment.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <thread>

#include "common/error.h"
#include "common/seed.h"
#include "common/time.h"
#include "sim/inverse_kinematics.h"

namespace ddpgfd::actor {

using ddpgfd_msgs::agent_command_t;
using ddpgfd_msgs::robot_state_t;
using ddpgfd_msgs::safety_status_t;
using ddpgfd_msgs::scene_reset_t;
using ddpgfd_msgs::scene_state_t;
using ArmQ = std::array<double, 7>;

namespace {

constexpr auto kHoldPeriod = std::chrono::milliseconds(100);   // zero commands while waiting (gate watchdog: 300 ms)
constexpr auto kResetPeriod = std::chrono::milliseconds(20);   // the reset P-controller's rate
constexpr auto kSceneRequestEvery = std::chrono::milliseconds(500);
constexpr double kLiftStep = 0.01;                              // m between lift waypoints
constexpr double kPathTolerance = 0.003;                        // m: a reset waypoint's tips within this of the line
constexpr auto kHeldBeforeRecovery = std::chrono::milliseconds(1000);  // held still this long: leave the box face
constexpr auto kWaypointTimeout = std::chrono::seconds(2);      // an intermediate waypoint not reached by then is passed
constexpr double kRestSpeed = 0.02;                             // rad/s: "at rest"

}  // namespace

ArmQ ResetVelocity(const ArmQ& waypoint, const double* q, bool last, double gain, double max_speed) {
  // The last waypoint: a joint P-controller, each joint's speed capped, so the
  // arm comes to rest on it. An intermediate one is only passed through:
  // heading for it at full speed (the largest joint at max_speed, the others
  // in proportion, so the joint-space direction is kept) instead of slowing
  // down at each one -- the P-controller's speed there falls to gain times
  // the pass-through tolerance, and a 1 cm waypoint each took ~0.35 s.
  ArmQ qd{};
  double largest = 0;
  for (size_t j = 0; j < 7; ++j) largest = std::max(largest, std::abs(waypoint[j] - q[j]));
  for (size_t j = 0; j < 7; ++j) {
    const double error = waypoint[j] - q[j];
    qd[j] = last || largest <= 0.0 ? std::clamp(gain * error, -max_speed, max_speed) : max_speed * error / largest;
  }
  return qd;
}

namespace {

double MaxAbsDiff(const ArmQ& a, const double* b) {
  double m = 0;
  for (size_t j = 0; j < 7; ++j) m = std::max(m, std::abs(a[j] - b[j]));
  return m;
}
double MaxAbs(const double* v) {
  double m = 0;
  for (size_t j = 0; j < 7; ++j) m = std::max(m, std::abs(v[j]));
  return m;
}

}  // namespace

void RobotEnvironmentConfig::Validate() const {
  if (key_file.empty()) throw StartupError("robot.key_file: the robot bus's key file is needed (`ddpgfd safety keys --out F`)");
  if (scene != "twin" && scene != "operator") throw StartupError("robot.scene: use twin | operator");
  auto positive = [](double v, double max, const char* key) {
    if (!(v > 0.0 && v <= max)) throw StartupError(std::string(key) + ": use (0, " + std::to_string(max) + "]");
  };
  positive(reset_speed, 2.0, "robot.reset_speed");
  positive(reset_gain, 50.0, "robot.reset_gain");
  positive(reset_tolerance, 0.2, "robot.reset_tolerance");
  positive(lift_height, 0.3, "robot.lift_height");
  positive(reset_timeout_s, 600.0, "robot.reset_timeout_s");
  positive(scene_timeout_s, 600.0, "robot.scene_timeout_s");
  positive(start_timeout_s, 3600.0, "robot.start_timeout_s");
  positive(max_state_age_s, 1.0, "robot.max_state_age_s");
}

void RegisterRobotEnvironmentConfig(ConfigRegistry& r, RobotEnvironmentConfig& c) {
  r.Add("robot.key_file", &c.key_file, "robot bus key file (env=robot)");
  r.Add("robot.scene", &c.scene, "who answers scene resets: twin | operator");
  r.Add("robot.reset_speed", &c.reset_speed, "largest joint speed of the reset motion, rad/s");
  r.Add("robot.reset_gain", &c.reset_gain, "gain of the reset's joint P-controller, 1/s");
  r.Add("robot.reset_tolerance", &c.reset_tolerance, "a reset waypoint is reached within this, rad");
  r.Add("robot.lift_height", &c.lift_height, "the plug is lifted this far before the arm goes back, m");
  r.Add("robot.reset_timeout_s", &c.reset_timeout_s, "a reset motion taking longer is given up");
  r.Add("robot.scene_timeout_s", &c.scene_timeout_s, "twin: a scene reset unanswered this long is logged and asked again");
  r.Add("robot.start_timeout_s", &c.start_timeout_s, "seconds to wait for the gate and the driver at start");
  r.Add("robot.max_state_age_s", &c.max_state_age_s, "an older ROBOT_STATE when acting aborts the episode");
}

RobotEnvironment::RobotEnvironment(bus::Bus& bus, const std::string& task, int32_t actor_id,
                                   RobotEnvironmentConfig config, Heartbeat* heartbeat)
    : config_((config.Validate(), std::move(config))),
      actor_id_(actor_id),
      env_(sim::GetInsertionTask(task)),
      scratch_(mj_makeData(env_.model())),
      watch_(bus, msgs::LoadWatchKeys(config_.key_file)),
      command_pub_(bus.MakePublisher(bus::kAgentCommand)),
      reset_pub_(bus.MakePublisher(bus::kSceneReset)),
      command_sender_(bus::kAgentCommand.name, msgs::RoleKey(config_.key_file, "actor"), actor_id, NowUtime()),
      reset_sender_(bus::kSceneReset.name, msgs::RoleKey(config_.key_file, "actor"), actor_id, command_sender_.session_id()),
      heartbeat_(heartbeat) {
  for (const auto& site : env_.spec().tips) tips_.push_back(mj_name2id(env_.model(), mjOBJ_SITE, site.c_str()));
  env_.Reset(0);
  const auto timeout = std::chrono::milliseconds(std::llround(config_.start_timeout_s * 1000));
  if (!watch_.WaitForStatus([](const safety_status_t&) { return true; }, timeout)) {
    throw StartupError("robot: no SAFETY_STATUS from a safety gate in " + std::to_string(config_.start_timeout_s) +
                       " s (is ddpgfd-safety running, with the same robot.key_file and bus.lcm_robot_url?)");
  }
  if (!watch_.WaitForState(0, timeout)) {
    throw StartupError("robot: no ROBOT_STATE from a driver in " + std::to_string(config_.start_timeout_s) + " s");
  }
  spdlog::info("robot actor {}: task {}, scene from {}, gate session {}", actor_id_, task, config_.scene,
               watch_.status()->session_id);
}

RobotEnvironment::~RobotEnvironment() {
  // The gate brings a silent agent's arm to rest anyway; this says so at once.
  if (gate_session_ != 0) Hold();
}

void RobotEnvironment::Send(const ArmQ& qd) {
  agent_command_t c{};
  c.gate_session_id = gate_session_;
  c.policy_version = policy_version_;
  for (size_t j = 0; j < 7; ++j) c.qd[j] = std::isfinite(qd[j]) ? qd[j] : 0.0;
  command_sender_.Stamp(c, NowUtime());
  command_pub_.PublishBestEffort(c);
  ++commands_sent_;
}

std::optional<robot_state_t> RobotEnvironment::FreshState() const {
  auto state = watch_.state();
  if (!state) return std::nullopt;
  const double age_s = static_cast<double>(NowUtime() - state->utime) * 1e-6;
  if (age_s > config_.max_state_age_s) return std::nullopt;
  return state;
}

std::string RobotEnvironment::GateProblem() const {
  const auto status = watch_.status();
  if (!status) return "no gate";
  if (status->session_id != gate_session_) return "the gate restarted (session " + std::to_string(status->session_id) + ")";
  if (status->state == safety_status_t::STATE_FAULT) return "the gate faulted (fault " + std::to_string(status->fault_code) + ")";
  return "";
}

bool RobotEnvironment::WaitForGate() {
  auto last_log = Clock::now() - std::chrono::hours(1);
  while (!interrupted()) {
    const auto status = watch_.status();
    const bool fault = !status || status->state == safety_status_t::STATE_FAULT;
    if (status && !fault && FreshState()) {
      if (status->session_id != gate_session_) {
        if (gate_session_ != 0) spdlog::warn("robot: a new gate session {}", status->session_id);
        gate_session_ = status->session_id;
      }
      return true;
    }
    if (Clock::now() - last_log > std::chrono::seconds(10)) {
      last_log = Clock::now();
      spdlog::warn("robot: waiting for {} (an operator clears a fault: `ddpgfd safety clear --key-file {}`)",
                   !status ? "SAFETY_STATUS" : fault ? "the gate to leave FAULT (" + std::to_string(status->fault_code) + ")"
                                                     : "a fresh ROBOT_STATE",
                   config_.key_file);
    }
    std::this_thread::sleep_for(kHoldPeriod);
  }
  return false;
}

std::vector<ArmQ> RobotEnvironment::ResetWaypoints(const robot_state_t& state, const ArmQ& start) {
  // Straight lines of the plug's tips, in kLiftStep steps, each waypoint by
  // inverse kinematics from the previous one: first up out of the socket
  // (when the plug is in or at it; a joint-space chord would drag it
  // through the socket's walls), then from there to the start pose's tips.
  // A straight Cartesian line between two points inside the gate's box
  // stays inside it (a box is convex), where a joint-space chord can leave
  // it -- and the gate then holds the arm short of the box face forever.
  const mjModel* m = env_.model();
  mjData* d = scratch_.get();
  auto tips_at = [&](const ArmQ& q) {
    for (int j = 0; j < 7; ++j) d->qpos[m->jnt_qposadr[j]] = q[static_cast<size_t>(j)];
    sim::SetPassiveJointsToRest(m, d, 7);
    mj_kinematics(m, d);
    std::vector<sim::SiteTarget> tips;
    for (int site : tips_) {
      sim::SiteTarget t;
      t.site = site;
      for (int i = 0; i < 3; ++i) t.pos[static_cast<size_t>(i)] = d->site_xpos[3 * site + i];
      tips.push_back(t);
    }
    return tips;
  };
  ArmQ q{};
  std::copy(std::begin(state.q), std::end(state.q), q.begin());
  std::vector<ArmQ> waypoints;
  auto line_to = [&](const std::vector<sim::SiteTarget>& to, const ArmQ& rest) {
    const auto from = tips_at(q);
    double distance = 0;
    for (size_t i = 0; i < from.size(); ++i) {
      distance = std::max(distance, std::hypot(to[i].pos[0] - from[i].pos[0], to[i].pos[1] - from[i].pos[1],
                                               to[i].pos[2] - from[i].pos[2]));
    }
    const int n = std::max(1, static_cast<int>(std::ceil(distance / kLiftStep)));
    for (int k = 1; k <= n; ++k) {
      auto targets = from;
      const double f = static_cast<double>(k) / n;
      for (size_t i = 0; i < targets.size(); ++i) {
        for (size_t c = 0; c < 3; ++c) targets[i].pos[c] = from[i].pos[c] + f * (to[i].pos[c] - from[i].pos[c]);
      }
      // Two tips on a line between two poses are not always exactly one rigid
      // body's (their distance shrinks while it turns): within kPathTolerance is the path.
      const sim::IkResult ik = sim::SolveIk(m, d, q, targets, rest);
      if (ik.error > kPathTolerance) {  // as far as it goes; the joint P-controller does the rest
        spdlog::warn("robot: the reset path stops at waypoint {} of {} (inverse kinematics {:.1f} mm off)", k, n,
                     1e3 * ik.error);
        return;
      }
      q = ik.q;
      waypoints.push_back(q);
    }
  };
  // In or at the socket: within 5 cm of it sideways and below lift_height above it.
  const auto socket = env_.socket_pose();
  const auto here = tips_at(q);
  const double dx = here[0].pos[0] - socket.pos[0], dy = here[0].pos[1] - socket.pos[1];
  if (std::hypot(dx, dy) < 0.05 && here[0].pos[2] - socket.pos[2] < config_.lift_height) {
    auto up = here;
    for (auto& t : up) t.pos[2] += config_.lift_height;
    line_to(up, q);
  }
  line_to(tips_at(start), start);
  waypoints.push_back(start);
  return waypoints;
}

bool RobotEnvironment::DriveThrough(const std::vector<ArmQ>& waypoints) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(std::llround(config_.reset_timeout_s * 1000));
  auto next = Clock::now();
  auto held_since = Clock::time_point::max();
  for (size_t w = 0; w < waypoints.size(); ++w) {
    const bool last = w + 1 == waypoints.size();
    // An intermediate waypoint the arm cannot reach (a plug jammed in its
    // socket holds it a little short, where the P-controller's push is
    // small) is passed after kWaypointTimeout: aiming at the next one pulls
    // harder -- hard enough to free it, or to fault the gate (force), which
    // an operator then clears.
    const auto waypoint_deadline = Clock::now() + kWaypointTimeout;
    while (last || Clock::now() <= waypoint_deadline) {
      if (interrupted() || !GateProblem().empty()) return false;
      if (Clock::now() > deadline) {
        const auto status = watch_.status();
        spdlog::warn("robot: the reset motion took more than {} s (waypoint {} of {}); trying again. The gate is in "
                     "state {}, has accepted {} commands and refused {} from a source it does not allow "
                     "(safety.actor_ids must hold this actor's id, {})",
                     config_.reset_timeout_s, w + 1, waypoints.size(), status ? status->state : -1,
                     status ? status->commands_accepted : 0, status ? status->rejected_source : 0, actor_id_);
        Hold();
        return false;
      }
      const auto state = FreshState();
      if (!state) return false;
      // Held at a face of the gate's box: every joint limited, the arm still.
      const auto status = watch_.status();
      const bool held = status && MaxAbs(state->qd) < kRestSpeed &&
                        std::all_of(std::begin(status->velocity_limited), std::end(status->velocity_limited) - 1,
                                    [](bool b) { return b; });
      held_since = held ? std::min(held_since, Clock::now()) : Clock::time_point::max();
      if (Clock::now() - held_since > kHeldBeforeRecovery) {
        LeaveBoxFace(*state, waypoints.back());
        return false;  // replanned from where that leaves the arm
      }
      const double error = MaxAbsDiff(waypoints[w], state->q);
      // Intermediate waypoints are passed through; the last one is reached at rest.
      if (error < config_.reset_tolerance * (last ? 1.0 : 3.0) && (!last || MaxAbs(state->qd) < kRestSpeed)) break;
      Send(ResetVelocity(waypoints[w], state->q, last, config_.reset_gain, config_.reset_speed));
      next += kResetPeriod;
      std::this_thread::sleep_until(next);
    }
  }
  Hold();
  return true;
}

void RobotEnvironment::LeaveBoxFace(const robot_state_t& state, const ArmQ& start) {
  // The gate bounds where each joint alone could take the tool while
  // braking, so at a face of its box it refuses any command in which one
  // joint moves the tool outward -- even one that moves it inward overall,
  // as a path back to the start does. A command along one axis's row of the
  // tool Jacobian, q' = s sign(d_k) J_k^T, moves the tool along that axis
  // with every joint's share in the same direction: the gate lets it through
  // when that axis is the blocked one. Tried axis by axis (the largest
  // distance to the start first) until the arm moves; then moved 1.5 s.
  const mjModel* m = env_.model();
  mjData* d = scratch_.get();
  const int flange = mj_name2id(m, mjOBJ_BODY, "flange");
  auto flange_at = [&](const ArmQ& q, std::vector<double>* jacp) {
    for (int j = 0; j < 7; ++j) d->qpos[m->jnt_qposadr[j]] = q[static_cast<size_t>(j)];
    sim::SetPassiveJointsToRest(m, d, 7);
    mj_kinematics(m, d);
    mj_comPos(m, d);
    if (jacp != nullptr) {
      jacp->assign(3 * static_cast<size_t>(m->nv), 0.0);
      mj_jacBody(m, d, jacp->data(), nullptr, flange);
    }
    const double* x = d->xpos + ptrdiff_t{3} * flange;
    return std::array<double, 3>{x[0], x[1], x[2]};
  };
  ArmQ q{};
  std::copy(std::begin(state.q), std::end(state.q), q.begin());
  std::vector<double> jac;
  const auto goal = flange_at(start, nullptr);
  const auto here = flange_at(q, &jac);
  std::array<int, 3> axes{0, 1, 2};
  std::sort(axes.begin(), axes.end(), [&](int a, int b) {
    return std::abs(goal[static_cast<size_t>(a)] - here[static_cast<size_t>(a)]) >
           std::abs(goal[static_cast<size_t>(b)] - here[static_cast<size_t>(b)]);
  });
  spdlog::warn("robot: the gate holds the arm at a face of its box (tool at {:.3f} {:.3f} {:.3f}); leaving it "
               "along one axis", here[0], here[1], here[2]);
  for (int k : axes) {
    const double sign = goal[static_cast<size_t>(k)] >= here[static_cast<size_t>(k)] ? 1.0 : -1.0;
    ArmQ qd{};
    double largest = 1e-9;
    for (size_t j = 0; j < 7; ++j) largest = std::max(largest, std::abs(jac[static_cast<size_t>(k) * static_cast<size_t>(m->nv) + j]));
    for (size_t j = 0; j < 7; ++j) {
      qd[j] = 0.5 * config_.reset_speed * sign * jac[static_cast<size_t>(k) * static_cast<size_t>(m->nv) + j] / largest;
    }
    auto until = Clock::now() + std::chrono::milliseconds(800);
    bool moved = false;
    while (Clock::now() < until && !interrupted() && GateProblem().empty()) {
      Send(qd);
      std::this_thread::sleep_for(kResetPeriod);
      const auto now = FreshState();
      if (!moved && now && MaxAbs(now->qd) > kRestSpeed) {
        moved = true;
        until = Clock::now() + std::chrono::milliseconds(1500);
      }
    }
    if (moved) break;
  }
  Hold();
}

bool RobotEnvironment::ResetScene(uint64_t seed) {
  ++reset_id_;
  ++scene_resets_;
  const int64_t id = reset_id_, session = reset_sender_.session_id();
  auto answered = [&](const scene_state_t& s) { return s.reset_id == id && s.requester_session_id == session; };
  const bool operator_scene = config_.scene == "operator";
  if (operator_scene) {
    spdlog::warn("robot: scene reset #{} -- place the socket for the next episode, then answer with `ddpgfd scene` "
                 "(it prompts for the pose)", id);
  }
  auto asked = Clock::now() - kSceneRequestEvery, since = Clock::now();
  while (!interrupted()) {
    if (watch_.WaitForScene(answered, kHoldPeriod)) return true;
    Hold();
    if (Clock::now() - asked >= kSceneRequestEvery) {
      scene_reset_t r{};
      r.reset_id = id;
      r.seed = static_cast<int64_t>(seed >> 1);  // int64 on the wire, non-negative
      reset_sender_.Stamp(r, NowUtime());
      reset_pub_.PublishBestEffort(r);
      asked = Clock::now();
    }
    const double waited = std::chrono::duration<double>(Clock::now() - since).count();
    if (!operator_scene && waited > config_.scene_timeout_s) {
      spdlog::warn("robot: scene reset #{} unanswered for {:.0f} s (is the driver a twin? else set robot.scene=operator)",
                   id, waited);
      since = Clock::now();
    }
  }
  return false;
}

std::vector<float> RobotEnvironment::Observe(const robot_state_t& state) {
  sim::InsertionEnv::MeasuredArm arm;
  for (size_t j = 0; j < 7; ++j) {
    arm.q[j] = state.q[j];
    arm.qd[j] = state.qd[j];
    arm.tau[j] = state.tau[j];
  }
  env_.SetMeasuredArm(arm);
  return env_.Observe();
}

std::vector<float> RobotEnvironment::Reset(uint64_t seed) {
  steps_ = 0;
  // The start pose: the task's home pose plus its joint noise, as sim/ draws it.
  std::mt19937_64 rng(DeriveSeed(seed, "robot-start-pose"));
  std::normal_distribution<double> noise(0.0, env_.spec().home_noise);
  ArmQ start{};
  for (size_t j = 0; j < 7; ++j) start[j] = env_.spec().home_q[j] + noise(rng);
  while (!interrupted()) {
    if (!WaitForGate()) break;
    const auto state = FreshState();
    if (!state) continue;
    const auto waypoints = ResetWaypoints(*state, start);
    if (!DriveThrough(waypoints)) continue;  // a fault, a stale state or a timeout: from the top
    if (!ResetScene(DeriveSeed(seed, "robot-scene"))) break;
    const auto scene = watch_.scene();
    sim::InsertionEnv::SocketPose pose;
    std::copy(std::begin(scene->socket_pos), std::end(scene->socket_pos), pose.pos.begin());
    std::copy(std::begin(scene->socket_quat), std::end(scene->socket_quat), pose.quat.begin());
    env_.SetSocketPose(pose);
    const auto now = FreshState();
    if (!now || !GateProblem().empty()) continue;
    next_tick_ = Clock::now();
    return Observe(*now);
  }
  // Interrupted: an observation of whatever is known (the caller stops).
  const auto state = watch_.state();
  return state ? Observe(*state) : env_.Observe();
}

sim::StepResult RobotEnvironment::Step(const std::vector<float>& action) {
  sim::StepResult result;
  auto abort = [&](const std::string& why) {
    Hold();
    ++aborted_;
    spdlog::warn("robot: episode aborted at step {}: {}", steps_, why);
    result.aborted = result.truncated = true;
    const auto state = watch_.state();
    result.obs = state ? Observe(*state) : env_.Observe();
    return result;
  };
  if (interrupted()) return abort("stopping");
  if (const std::string problem = GateProblem(); !problem.empty()) return abort(problem);
  ArmQ qd{};
  for (size_t j = 0; j < 7; ++j) {
    const float a = j < action.size() && std::isfinite(action[j]) ? std::clamp(action[j], -1.0f, 1.0f) : 0.0f;
    qd[j] = sim::InsertionEnv::kActionScale * a;
  }
  Send(qd);
  // One control period on absolute deadlines; a period missed entirely (a
  // stall) is not made up with a burst of short steps.
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(sim::InsertionEnv::kControlPeriod));
  next_tick_ += period;
  if (next_tick_ < Clock::now()) next_tick_ = Clock::now() + period;
  // Half-way, the same command again: the gate's agent watchdog sees a live agent.
  std::this_thread::sleep_until(next_tick_ - period / 2);
  if (interrupted()) return abort("stopping");
  Send(qd);
  std::this_thread::sleep_until(next_tick_);
  const auto state = FreshState();
  if (!state) return abort("ROBOT_STATE is stale or missing");
  if (const std::string problem = GateProblem(); !problem.empty()) return abort(problem);
  ++steps_;
  result.obs = Observe(*state);
  const sim::InsertionEnv::Rewards r = env_.ComputeRewards();
  result.sparse_reward = static_cast<float>(r.sparse);
  result.shaped_reward = static_cast<float>(r.shaped);
  result.success = r.success;
  result.terminated = r.success;
  result.truncated = steps_ >= max_steps();
  if ((result.terminated && config_.hold_at_goal) || result.truncated) Hold();
  return result;
}

}  // namespace ddpgfd::actor
