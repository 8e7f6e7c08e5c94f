// The safety gate's pipeline: hand-checked pieces, then properties over a
// million ticks of random, NaN and huge commands: the output is always
// finite, never above the velocity, acceleration or jerk limits, and the
// arm it drives never passes a soft limit by more than 0.005 rad.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <cstdio>
#include <random>

#include "safety/pipeline.h"

namespace ddpgfd::safety {
namespace {

TEST(Limits, SawyerTableIsConsistent) {
  const JointLimits l = SawyerLimits();
  EXPECT_EQ(l.Check(), "");
  EXPECT_DOUBLE_EQ(l.v_max[0], 0.5 * 1.74);  // half the URDF's
  EXPECT_DOUBLE_EQ(l.q_min[1], -3.8095);
  JointLimits bad = l;
  bad.j_max[3] = 0.0;
  EXPECT_NE(bad.Check(), "");
}

TEST(ForceTerm, DeadBandThenLowPass) {
  ForceTermConfig c;
  c.deadband = 1.0;
  c.lowpass_alpha = 1.0;  // no filtering: the dead band alone
  JointArray filter{};
  JointArray tau{};
  tau[0] = 3.0;
  tau[1] = -0.5;
  tau[2] = -4.0;
  const JointArray f = FilterForce(tau, c, filter);
  EXPECT_DOUBLE_EQ(f[0], 2.0);
  EXPECT_DOUBLE_EQ(f[1], 0.0);
  EXPECT_DOUBLE_EQ(f[2], -3.0);
  c.lowpass_alpha = 0.1;
  filter = {};
  tau = {};
  tau[0] = 3.0;  // 2.0 after the dead band
  for (int n = 0; n < 5; ++n) FilterForce(tau, c, filter);
  EXPECT_NEAR(filter[0], 2.0 * (1.0 - std::pow(0.9, 5)), 1e-12);  // 2 (1 - 0.9^n), by hand
  tau[0] = NAN;
  const double before = filter[0];
  FilterForce(tau, c, filter);
  EXPECT_EQ(filter[0], before);  // a NaN reading leaves the filter as it was
}

TEST(StoppingSpeed, StopsWithinTheDistance) {
  const double a = 10.0, j = 5000.0, dt = 0.001, tau = 2.0 * a / j + dt;
  for (double d : {0.0005, 0.01, 0.1, 1.0}) {
    const double v = StoppingSpeed(d, a, j, dt);
    EXPECT_GT(v, 0.0);
    EXPECT_NEAR(v * tau + v * v / (2.0 * a), d, 1e-12) << d;  // the stopping distance it promises
  }
  EXPECT_EQ(StoppingSpeed(0.0, a, j), 0.0);
  EXPECT_EQ(StoppingSpeed(-0.1, a, j), 0.0);
}

TEST(SoftLimits, OnlyInwardPastTheLimitAndFaultPastTheHardMargin) {
  const JointLimits l = SawyerLimits();
  JointArray q{}, u{};
  u.fill(1.0);
  q[0] = l.soft_max(0) + 0.01;  // past the soft max: outward (+) motion removed
  q[1] = l.soft_min(1) - 0.01;  // past the soft min: may still go up (+)
  EXPECT_EQ(SoftJointLimits(q, u, l), PipelineFault::kNone);
  EXPECT_EQ(u[0], 0.0);
  EXPECT_EQ(u[1], 1.0);
  JointArray down{};
  down.fill(-1.0);
  SoftJointLimits(q, down, l);
  EXPECT_EQ(down[0], -1.0);
  EXPECT_EQ(down[1], 0.0);
  q[2] = l.q_max[2] - l.hard_margin / 2;
  EXPECT_EQ(SoftJointLimits(q, u, l), PipelineFault::kHardLimit);
}

TEST(LimitRate, RampsWithoutJumpOrOvershoot) {
  const JointLimits l = SawyerLimits();
  Motion m;
  JointArray u{};
  u[0] = 0.5 * l.v_max[0];  // 0.435 rad/s
  double prev_v = 0.0;
  int ticks = 0;
  for (; ticks < 2000 && m.v[0] < u[0] - 1e-12; ++ticks) {
    m = LimitRate(u, m, l);
    EXPECT_GE(m.v[0], prev_v);  // monotonic
    // Ticks round the braking curve: overshoot stays within 2 j dt^2 (0.01 rad/s).
    EXPECT_LE(m.v[0], u[0] + 2 * l.j_max[0] * kTickS * kTickS);
    prev_v = m.v[0];
  }
  EXPECT_LT(ticks, 2000);
  // 0.435 rad/s at <= 10 rad/s^2 takes at least 44 ticks.
  EXPECT_GE(ticks, 44);
  for (int t = 0; t < 200; ++t) m = LimitRate(u, m, l);
  EXPECT_NEAR(m.v[0], u[0], 1e-9);  // and settles on the target
  EXPECT_NEAR(m.a[0], 0.0, 1e-6);
}

struct Check {
  const JointLimits& l;
  void Tick(const Motion& before, const PipelineOutput& out, const Motion& after, int64_t t) const {
    for (size_t j = 0; j < kJoints; ++j) {
      ASSERT_TRUE(std::isfinite(out.v[j])) << t;
      ASSERT_LE(std::abs(out.v[j]), l.v_max[j] * (1 + 1e-12)) << "velocity, tick " << t << " joint " << j;
      const double a = (after.v[j] - before.v[j]) / kTickS;
      ASSERT_LE(std::abs(a), l.a_max[j] * (1 + 1e-9)) << "acceleration, tick " << t << " joint " << j;
      ASSERT_LE(std::abs(a - before.a[j]) / kTickS, l.j_max[j] * (1 + 1e-6)) << "jerk, tick " << t << " joint " << j;
    }
  }
};

CartesianLimits NoBox() {
  CartesianLimits box;
  box.box_min = Vector3::Constant(-10.0);
  box.box_max = Vector3::Constant(10.0);
  box.speed_cap = 100.0;
  return box;
}

TEST(Pipeline, AMillionTicksOfHostileCommandsStayInsideTheLimits) {
  const JointLimits l = SawyerLimits();
  const ForceTermConfig c;
  const CartesianLimits box = NoBox();
  const Check check{l};
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  PipelineState s;
  PipelineInput in;
  for (int j = 0; j < kJoints; ++j) {  // start anywhere inside the soft limits
    in.q[static_cast<size_t>(j)] = l.soft_min(j) + unit(rng) * (l.soft_max(j) - l.soft_min(j));
  }
  double worst_excess = 0.0;
  for (int64_t t = 0; t < 1'000'000; ++t) {
    if (t % 180 == 0) {  // a new agent command about every 180 ms (5-6 Hz)
      in.agent_active = unit(rng) > 0.05;
      for (size_t j = 0; j < kJoints; ++j) {
        const double r = unit(rng);
        in.u_agent[j] = r < 0.02   ? std::numeric_limits<double>::quiet_NaN()
                        : r < 0.04 ? (unit(rng) < 0.5 ? -1e300 : 1e300)
                        : r < 0.06 ? std::numeric_limits<double>::infinity()
                                   : (unit(rng) * 2 - 1) * 3 * l.v_max[j];  // up to 3x the limit
        in.tau_ext[j] = unit(rng) < 0.01 ? NAN : (unit(rng) * 2 - 1) * 20;
      }
    }
    const Motion before = s.motion;
    const PipelineOutput out = Step(in, l, c, box, s);
    ASSERT_NE(out.fault, PipelineFault::kNonFiniteOutput);
    check.Tick(before, out, s.motion, t);
    for (int j = 0; j < kJoints; ++j) {
      const auto i = static_cast<size_t>(j);
      in.q[i] += out.v[i] * kTickS;  // the arm follows the command exactly
      worst_excess = std::max({worst_excess, in.q[i] - l.soft_max(j), l.soft_min(j) - in.q[i]});
    }
  }
  EXPECT_LE(worst_excess, 0.005) << "past a soft limit by " << worst_excess << " rad";
  EXPECT_GT(worst_excess, -0.01) << "the commands never drove a joint near its soft limit: no test";
}

TEST(Pipeline, BadStateDeceleratesAndFaults) {
  const JointLimits l = SawyerLimits();
  PipelineState s;
  PipelineInput in;
  in.agent_active = true;
  in.u_agent.fill(0.5);
  for (int t = 0; t < 300; ++t) Step(in, l, {}, NoBox(), s);  // moving
  const double moving = s.motion.v[0];
  ASSERT_GT(moving, 0.4);
  in.q[3] = NAN;
  const PipelineOutput out = Step(in, l, {}, NoBox(), s);
  EXPECT_EQ(out.fault, PipelineFault::kNonFiniteState);
  EXPECT_LT(out.v[0], moving);  // braking, not a jump to 0 and not going on
  EXPECT_GT(out.v[0], moving - l.a_max[0] * kTickS - 1e-12);
  for (int t = 0; t < 1000; ++t) Step(in, l, {}, NoBox(), s);
  for (size_t j = 0; j < kJoints; ++j) EXPECT_EQ(s.motion.v[j], 0.0) << j;  // at rest
}

TEST(CartesianBox, SpeedCapAndStoppingBeforeTheWall) {
  const JointLimits l = SawyerLimits();
  const JointArray home{0, -1.18, 0, 2.18, 0, 0.57, 3.3161};
  CartesianLimits box;
  Vector3 p;
  Jacobian J;
  ToolPointAndJacobian(home, box.tool_offset, &p, &J);
  // Joint 0 swings the tool sideways (along y at the home pose); a wall 5 cm
  // to the side it swings to, the other walls far away.
  JointArray u{};
  u[0] = 0.8;
  const double side = (J.col(0)).y() > 0 ? 1.0 : -1.0;
  box.box_min = p - Vector3(1, 1, 1);
  box.box_max = p + Vector3(1, 1, 1);
  (side > 0 ? box.box_max.y() : box.box_min.y()) = p.y() + side * 0.05;
  const double speed = (J.col(0) * 0.8).norm();
  ASSERT_GT(speed, 0.25);  // 0.8 rad/s at this reach is over the cap
  EXPECT_NEAR(CartesianScale(p, J, u, Motion{}, l, box), 0.25 / speed, 1e-9);
  // Drive it at the wall: it arrives, slows down, and stops before it.
  PipelineState st;
  PipelineInput in;
  in.q = home;
  in.agent_active = true;
  in.u_agent = u;
  double closest = 1.0;
  for (int t = 0; t < 3000; ++t) {
    const PipelineOutput out = Step(in, l, {}, box, st);
    for (size_t j = 0; j < kJoints; ++j) in.q[j] += out.v[j] * kTickS;
    ToolPointAndJacobian(in.q, box.tool_offset, &p, &J);
    const double gap = side > 0 ? box.box_max.y() - p.y() : p.y() - box.box_min.y();
    ASSERT_GE(gap, 0.0) << "through the wall at tick " << t;
    closest = std::min(closest, gap);
  }
  EXPECT_LT(closest, 0.02);  // it got there (aiming 1 cm inside)
  EXPECT_NEAR(st.motion.v[0], 0.0, 1e-6);  // and rests
  // Outside the box: further out is stopped, back in passes.
  (side > 0 ? box.box_max.y() : box.box_min.y()) = p.y() - side * 0.02;  // the wall now 2 cm behind it
  EXPECT_EQ(CartesianScale(p, J, u, Motion{}, l, box), 0.0);
  JointArray back{};
  back[0] = -0.8;
  EXPECT_GT(CartesianScale(p, J, back, Motion{}, l, box), 0.0);
}

TEST(CartesianBox, HostileCommandsKeepTheToolInsideTheBox) {
  const JointLimits l = SawyerLimits();
  const JointArray home{0, -1.18, 0, 2.18, 0, 0.57, 3.3161};  // flange down, in front (sawyer.md)
  CartesianLimits box;
  box.tool_offset = Vector3(0, 0, 0.1);  // a 10 cm tool
  Vector3 p0;
  Jacobian J;
  ToolPointAndJacobian(home, box.tool_offset, &p0, &J);
  box.box_min = p0 - Vector3(0.15, 0.15, 0.1);
  box.box_max = p0 + Vector3(0.15, 0.15, 0.1);
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  PipelineState s;
  PipelineInput in;
  in.q = home;
  in.agent_active = true;
  double worst_out = -1.0, fastest = 0.0, nearest = 1.0;
  for (int64_t t = 0; t < 300'000; ++t) {
    if (t % 180 == 0) {
      for (size_t j = 0; j < kJoints; ++j) {
        in.u_agent[j] = unit(rng) < 0.02 ? NAN : (unit(rng) * 2 - 1) * 2 * l.v_max[j];
      }
    }
    const PipelineOutput out = Step(in, l, {}, box, s);
    ASSERT_TRUE(AllFinite(out.v));
    for (size_t j = 0; j < kJoints; ++j) in.q[j] += out.v[j] * kTickS;
    Vector3 p;
    ToolPointAndJacobian(in.q, box.tool_offset, &p, &J);
    const Vector3 out_lo = box.box_min - p, out_hi = p - box.box_max;
    worst_out = std::max(worst_out, std::max(out_lo.maxCoeff(), out_hi.maxCoeff()));
    nearest = std::min(nearest, std::min((-out_lo).minCoeff(), (-out_hi).minCoeff()));
    Eigen::Matrix<double, kJoints, 1> v;
    for (int j = 0; j < kJoints; ++j) v[j] = out.v[static_cast<size_t>(j)];
    fastest = std::max(fastest, (J * v).norm());
  }
  EXPECT_LE(worst_out, 0.005) << "the tool left the box by " << worst_out << " m";
  EXPECT_LT(nearest, box.prediction_margin + 0.005) << "the commands never brought the tool near a wall: no test";
  std::printf("worst excursion past a wall %.4f m, nearest approach %.4f m\n", worst_out, nearest);
  // The cap bounds the target; the actual tool speed while joints reverse
  // and brake on their own can exceed it (reported, not asserted: an open item).
  std::printf("fastest tool speed under hostile commands: %.3f m/s\n", fastest);
}

}  // namespace
}  // namespace ddpgfd::safety
