#include "safety/pipeline.h"

#include <algorithm>
#include <cmath>

namespace ddpgfd::safety {

bool AllFinite(const JointArray& x) {
  return std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); });
}

JointArray FilterForce(const JointArray& tau_ext, const ForceTermConfig& c, JointArray& filter) {
  if (!AllFinite(tau_ext)) return filter;
  for (size_t j = 0; j < kJoints; ++j) {
    const double t = tau_ext[j];
    const double banded = std::abs(t) <= c.deadband ? 0.0 : t - std::copysign(c.deadband, t);
    filter[j] = c.lowpass_alpha * banded + (1.0 - c.lowpass_alpha) * filter[j];
  }
  return filter;
}

JointArray Blend(const JointArray& u_agent, const JointArray& f, const ForceTermConfig& c) {
  JointArray u{};
  for (size_t j = 0; j < kJoints; ++j) {
    const double agent = std::isfinite(u_agent[j]) ? u_agent[j] : 0.0;
    u[j] = c.k_a * agent + c.k_f * f[j];
  }
  return u;
}

JointArray ClampVelocity(const JointArray& u, const JointLimits& l) {
  JointArray out{};
  for (size_t j = 0; j < kJoints; ++j) out[j] = std::isfinite(u[j]) ? std::clamp(u[j], -l.v_max[j], l.v_max[j]) : 0.0;
  return out;
}

double StoppingSpeed(double distance, double a_max, double j_max, double dt) {
  if (!(distance > 0.0)) return 0.0;
  // Solve v tau + v^2 / (2 a) = d for v >= 0, tau = 2 a / j + dt.
  const double tau = 2.0 * a_max / j_max + dt;
  return a_max * (-tau + std::sqrt(tau * tau + 2.0 * distance / a_max));
}

PipelineFault SoftJointLimits(const JointArray& q, JointArray& u, const JointLimits& l) {
  PipelineFault fault = PipelineFault::kNone;
  for (int j = 0; j < kJoints; ++j) {
    const auto i = static_cast<size_t>(j);
    const double lo = l.soft_min(j), hi = l.soft_max(j);
    const double up = StoppingSpeed(hi - q[i], l.a_max[i], l.j_max[i]);    // 0 past the soft max
    const double down = StoppingSpeed(q[i] - lo, l.a_max[i], l.j_max[i]);  // 0 past the soft min
    u[i] = std::clamp(u[i], -down, up);
    if (q[i] > l.q_max[i] - l.hard_margin || q[i] < l.q_min[i] + l.hard_margin) fault = PipelineFault::kHardLimit;
  }
  return fault;
}

Motion LimitRate(const JointArray& u, const Motion& previous, const JointLimits& l, double dt) {
  Motion out;
  for (size_t j = 0; j < kJoints; ++j) {
    const double v0 = previous.v[j], a0 = previous.a[j], jj = l.j_max[j], jdt = jj * dt;
    // From acceleration a, ramping it to 0 at the jerk limit adds
    // a^2 / (2 j) + |a| dt / 2 of velocity: the most acceleration that still
    // stops changing within `room` of velocity.
    const double half = jdt / 2.0;
    auto brake = [&](double room) { return -half + std::sqrt(half * half + 2.0 * jj * std::max(room, 0.0)); };
    const double dv = u[j] - v0;
    // Towards the target without overshooting it, and never towards more than
    // v_max (a target that drops while accelerating must not push v past it).
    // The braking curve is planned to v_max - margin: ticks round it by up to
    // about j dt^2, and the margin keeps that rounding below v_max.
    const double margin = 2.0 * jdt * dt;
    const double up = std::min({l.a_max[j], brake(l.v_max[j] - margin - v0), dv >= 0 ? brake(dv) : l.a_max[j]});
    const double down = std::min({l.a_max[j], brake(l.v_max[j] - margin + v0), dv <= 0 ? brake(-dv) : l.a_max[j]});
    double a = std::clamp(dv / dt, -down, up);
    a = std::clamp(a, a0 - jdt, a0 + jdt);       // jerk
    a = std::clamp(a, -l.a_max[j], l.a_max[j]);  // acceleration
    // Velocity last: the braking bounds above keep this from cutting in
    // (which would break the jerk limit) except for rounding.
    const double v = std::clamp(v0 + a * dt, -l.v_max[j], l.v_max[j]);
    out.v[j] = v;
    out.a[j] = (v - v0) / dt;
  }
  return out;
}

namespace {

Eigen::Matrix<double, kJoints, 1> AsVector(const JointArray& x) {
  Eigen::Matrix<double, kJoints, 1> v;
  for (int j = 0; j < kJoints; ++j) v[j] = x[static_cast<size_t>(j)];
  return v;
}

}  // namespace

double CartesianScale(const Vector3& p, const Jacobian& J, const JointArray& u,
                      const Motion& previous, const JointLimits& l, const CartesianLimits& c) {
  // The target's tool speed within the cap.
  const double target_speed = (J * AsVector(u)).norm();
  const double s_max = target_speed > c.speed_cap ? c.speed_cap / target_speed : 1.0;
  const double speed_now = (J * AsVector(previous.v)).norm();
  // The stop is aimed margin inside the walls (the prediction is an
  // approximation); outside that on an axis, the axis may not go further out.
  const Vector3 margin = Vector3::Constant(c.prediction_margin);
  const Vector3 lo = (c.box_min + margin).cwiseMin(p), hi = (c.box_max - margin).cwiseMax(p);
  // Feasible: the motion the rate limiter makes of s u next tick neither
  // speeds the tool past the cap nor has a stopping point outside the box
  // (one tick of it, then each joint braking: v tau + v^2 / (2 a_max), the
  // StoppingSpeed worst case, mapped through J).
  auto feasible = [&](double s) {
    JointArray target{};
    for (size_t j = 0; j < kJoints; ++j) target[j] = s * u[j];
    const Motion next = LimitRate(target, previous, l);
    JointArray travel{};
    for (size_t i = 0; i < kJoints; ++i) {
      const double v = next.v[i], tau = 2.0 * l.a_max[i] / l.j_max[i] + kTickS;
      travel[i] = v * kTickS + std::copysign(v * v / (2.0 * l.a_max[i]) + std::abs(v) * tau, v);
    }
    const double speed = (J * AsVector(next.v)).norm();
    if (speed > c.speed_cap && speed > speed_now) return false;
    // Joints brake on their own, each reaching its travel at its own time:
    // along each axis the tool can be anywhere between the sums of the
    // joints' negative and positive contributions (first order in J; the
    // margin covers the rest).
    for (int k = 0; k < 3; ++k) {
      double reach_lo = 0.0, reach_hi = 0.0;
      for (int j = 0; j < kJoints; ++j) {
        const double d = J(k, j) * travel[static_cast<size_t>(j)];
        (d > 0 ? reach_hi : reach_lo) += d;
      }
      if (p[k] + reach_hi > hi[k] || p[k] + reach_lo < lo[k]) return false;
    }
    return true;
  };
  if (feasible(s_max)) return s_max;
  if (!feasible(0.0)) return 0.0;  // already committed: brake as hard as the limits allow
  double good = 0.0, bad = s_max;
  for (int k = 0; k < 30; ++k) {
    const double mid = 0.5 * (good + bad);
    (feasible(mid) ? good : bad) = mid;
  }
  return good;
}

PipelineOutput Step(const PipelineInput& in, const JointLimits& l, const ForceTermConfig& c,
                    const CartesianLimits& box, PipelineState& s) {
  PipelineOutput out;
  JointArray u{};
  if (!AllFinite(in.q)) {
    out.fault = PipelineFault::kNonFiniteState;  // u stays 0: decelerate to rest
  } else {
    const JointArray f = FilterForce(in.tau_ext, c, s.force_filter);
    if (in.agent_active) u = Blend(in.u_agent, f, c);
    u = ClampVelocity(u, l);
    out.fault = SoftJointLimits(in.q, u, l);
    Vector3 p;
    Jacobian J;
    ToolPointAndJacobian(in.q, box.tool_offset, &p, &J);
    const double scale = CartesianScale(p, J, u, s.motion, l, box);
    for (double& x : u) x *= scale;
  }
  s.motion = LimitRate(u, s.motion, l);
  if (!AllFinite(s.motion.v) || !AllFinite(s.motion.a)) {
    s.motion = Motion{};
    out.fault = PipelineFault::kNonFiniteOutput;
  }
  out.v = s.motion.v;
  return out;
}

}  // namespace ddpgfd::safety
