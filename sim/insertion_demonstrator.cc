#include "sim/insertion_demonstrator.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "common/error.h"
#include "sim/insertion_env.h"

namespace ddpgfd::sim {

namespace {

using Vec3 = std::array<double, 3>;

Vec3 SitePos(const mjData* d, int site) {
  const mjtNum* p = d->site_xpos + 3 * static_cast<ptrdiff_t>(site);
  return {p[0], p[1], p[2]};
}
Vec3 Add(const Vec3& a, const Vec3& b, double s = 1.0) { return {a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]}; }
Vec3 Lerp(const Vec3& a, const Vec3& b, double u) { return {a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), a[2] + u * (b[2] - a[2])}; }
Vec3 Unit(const Vec3& v) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / n, v[1] / n, v[2] / n};
}

}  // namespace

InsertionDemonstrator::InsertionDemonstrator(const InsertionTaskSpec& spec, const std::string& models_dir)
    : spec_(spec), model_(LoadTaskModel(models_dir, spec.model_file, spec.plug_file)), data_(mj_makeData(model_.get())) {
  const mjModel* m = model_.get();
  socket_body_ = mj_name2id(m, mjOBJ_BODY, "socket");
  for (const auto& s : spec_.tips) tips_.push_back(mj_name2id(m, mjOBJ_SITE, s.c_str()));
  for (const auto& s : spec_.goals) goals_.push_back(mj_name2id(m, mjOBJ_SITE, s.c_str()));
  for (const auto& s : spec_.openings) openings_.push_back(mj_name2id(m, mjOBJ_SITE, s.c_str()));
}

void InsertionDemonstrator::Reset(uint64_t seed) {
  rng_.seed(seed ^ 0x5eedULL);
  planned_ = false;
}

std::vector<float> InsertionDemonstrator::Act(const std::vector<float>& obs) {
  if (!planned_) {
    follower_ = TrajectoryFollower(Plan(obs), InsertionEnv::kControlPeriod, InsertionEnv::kActionScale);
    planned_ = true;
  }
  return follower_.Act(obs);
}

std::vector<ArmQ> InsertionDemonstrator::Plan(const std::vector<float>& obs) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  // The socket where the observation says it is; the arm where it is.
  for (int i = 0; i < 3; ++i) m->body_pos[3 * socket_body_ + i] = obs[21 + static_cast<size_t>(i)];
  for (int i = 0; i < 4; ++i) m->body_quat[4 * socket_body_ + i] = obs[24 + static_cast<size_t>(i)];
  ArmQ q{};
  for (size_t j = 0; j < 7; ++j) q[j] = obs[j];
  mj_resetData(m, d);
  for (int j = 0; j < 7; ++j) d->qpos[m->jnt_qposadr[j]] = q[static_cast<size_t>(j)];
  SetPassiveJointsToRest(m, d, 7);
  mj_kinematics(m, d);

  const size_t n = tips_.size();
  std::vector<Vec3> start(n), approach(n), align(n), insert(n);
  const Vec3 axis = Unit(Add(SitePos(d, openings_[0]), SitePos(d, goals_[0]), -1.0));  // out of the socket
  // A lateral direction for the wobble and the overshoot.
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double angle = 2.0 * M_PI * unit(rng_);
  Vec3 side = Unit({std::cos(angle), std::sin(angle), 0.0});
  for (size_t i = 0; i < n; ++i) {
    start[i] = SitePos(d, tips_[i]);
    approach[i] = Add(SitePos(d, openings_[i]), axis, 0.04);
    align[i] = Add(SitePos(d, openings_[i]), axis, 0.003);
    insert[i] = Add(SitePos(d, goals_[i]), axis, -0.003);
  }
  const InsertionTaskSpec::DemoStyle& style = spec_.demo;
  // Drawn in this order whatever the style, so a task's demonstrations stay
  // the same when another task's style changes.
  const double speed = style.speed_min + (style.speed_max - style.speed_min) * unit(rng_);  // > 1 is slower
  const double wobble = style.wobble_max * unit(rng_);  // m
  const bool overshoot = unit(rng_) < style.overshoot_probability;
  struct Segment {
    std::vector<Vec3> from, to;
    int steps;
    double wobble;
  };
  std::vector<Segment> segments;
  auto steps_of = [&](double nominal) { return std::max(1, static_cast<int>(std::lround(nominal * speed))); };
  // A straight move cut into `stops` + 1 parts with a one-step stop between.
  auto move = [&](const std::vector<Vec3>& from, const std::vector<Vec3>& to, int steps, double wob, int stops) {
    std::vector<Vec3> a = from;
    int done = 0;
    for (int part = 1; part <= stops + 1; ++part) {
      const double u = static_cast<double>(part) / (stops + 1);
      std::vector<Vec3> b = to;  // the end exactly, not a rounded lerp to it
      if (part <= stops) {
        for (size_t i = 0; i < n; ++i) b[i] = Lerp(from[i], to[i], u);
      }
      const int until = static_cast<int>(std::lround(steps * u));
      segments.push_back({a, b, std::max(1, until - done), wob});
      if (part <= stops) segments.push_back({b, b, 1, 0.0});
      done = until;
      a = b;
    }
  };
  if (overshoot) {
    std::vector<Vec3> past(n);
    for (size_t i = 0; i < n; ++i) past[i] = Add(approach[i], side, 0.015);
    move(start, past, steps_of(9), wobble, style.hesitations);
    move(past, approach, steps_of(3), wobble, 0);
  } else {
    move(start, approach, steps_of(10), wobble, style.hesitations);
  }
  if (style.miss_max > 0.0) {
    // Arrive above the opening off its axis, see it, correct.
    const double miss = style.miss_min + (style.miss_max - style.miss_min) * unit(rng_);
    const double miss_angle = 2.0 * M_PI * unit(rng_);
    const Vec3 across = Unit({std::cos(miss_angle), std::sin(miss_angle), 0.0});
    std::vector<Vec3> off(n);
    for (size_t i = 0; i < n; ++i) off[i] = Add(align[i], across, miss);
    move(approach, off, steps_of(5), 0.2 * wobble, 0);
    move(off, align, 2, 0.0, 0);
  } else {
    move(approach, align, steps_of(5), 0.2 * wobble, 0);
  }
  segments.push_back({align, align, 1, 0.0});  // a pause at the opening, as a person makes
  move(align, insert, steps_of(8), 0.0, 0);

  std::vector<ArmQ> plan{q};
  const ArmQ& rest = spec_.home_q;
  int t = 0;
  for (const Segment& seg : segments) {
    for (int k = 1; k <= seg.steps; ++k, ++t) {
      const double u = static_cast<double>(k) / seg.steps;
      const double lateral = seg.wobble * std::sin(2.0 * M_PI * t / 7.0) * (1.0 - u * 0.5);
      std::vector<SiteTarget> targets;
      for (size_t i = 0; i < n; ++i) {
        targets.push_back({tips_[i], Add(Lerp(seg.from[i], seg.to[i], u), side, lateral), spec_.w_goal[i]});
      }
      const IkResult ik = SolveIk(m, d, plan.back(), targets, rest);
      plan.push_back(ik.q);
    }
  }
  return plan;
}

}  // namespace ddpgfd::sim
