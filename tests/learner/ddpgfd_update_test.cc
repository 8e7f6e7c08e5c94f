// The DDPGfD update on a hand-computed batch: losses, gradients and priorities
// exactly as the paper's formulas give them; target networks on schedule.
#include "learner/ddpgfd_update.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "nn/isa_kernels.h"

namespace ddpgfd::learner {
namespace {

// Linear critic Q(s, a) = w1 s + w2 a + b and actor pi(s) = tanh(u s + c): small
// enough to compute every quantity by hand.
constexpr double kW1 = 1.0, kW2 = 2.0, kB = 0.5, kU = 0.5, kC = 0.1;

DdpgfdConfig HandConfig() {
  DdpgfdConfig c;
  c.obs_dim = 1;
  c.act_dim = 1;
  c.actor_hidden = {};
  c.critic_hidden = {};
  c.gamma = 0.9f;
  c.lambda1 = 1.0f;
  c.lambda2 = 0.01f;
  c.lambda3 = 1.0f;
  c.eps = 1e-3f;
  c.eps_demo = 0.1f;
  c.target_period = 2;
  return c;
}

void SetHandParams(DdpgfdLearner& l) {
  l.mutable_actor().params() << static_cast<float>(kU), static_cast<float>(kC);
  l.mutable_critic().params() << static_cast<float>(kW1), static_cast<float>(kW2), static_cast<float>(kB);
  l.SyncTargets();
}

core::TransitionBatch HandBatch() {
  core::TransitionBatch b;
  b.Resize(1, 1, 2);
  // item 0: a demonstration mid-episode; item 1: an agent step that reached the goal.
  b.s << 1.0f, -1.0f;
  b.a << 0.2f, -0.4f;
  b.r << 0.0f, 10.0f;
  b.s_next << 2.0f, 0.0f;
  b.done << 0.0f, 1.0f;
  b.n_step_return << 0.5f, 10.0f;
  b.s_n << 3.0f, 0.0f;
  b.gamma_n << 0.5f, 0.25f;
  b.n_step_done << 0.0f, 1.0f;
  b.is_demo << 1.0f, 0.0f;
  b.weight << 1.0f, 0.5f;
  return b;
}

double Pi(double s) { return std::tanh(kU * s + kC); }
double Q(double s, double a) { return kW1 * s + kW2 * a + kB; }

TEST(DdpgfdUpdate, HandComputedLossesGradientsAndPriorities) {
  DdpgfdLearner learner(HandConfig());
  SetHandParams(learner);
  const auto batch = HandBatch();
  std::vector<double> priorities;
  const UpdateMetrics m = learner.Update(batch, &priorities);

  const double gamma = 0.9, s[] = {1, -1}, a[] = {0.2, -0.4}, r[] = {0, 10}, s1[] = {2, 0}, done[] = {0, 1},
               rn[] = {0.5, 10}, sn[] = {3, 0}, gn[] = {0.5, 0.25}, nd[] = {0, 1}, w[] = {1, 0.5}, demo[] = {1, 0};
  double l1 = 0, ln = 0, dw1 = 0, dw2 = 0, db = 0, actor_q = 0, du = 0, dc = 0, abs_td = 0, mean_q = 0;
  double td[2];
  for (int i = 0; i < 2; ++i) {
    const double y1 = r[i] + gamma * (1 - done[i]) * Q(s1[i], Pi(s1[i]));  // R_1
    const double yn = rn[i] + gn[i] * (1 - nd[i]) * Q(sn[i], Pi(sn[i]));  // R_n
    const double q = Q(s[i], a[i]);
    td[i] = y1 - q;
    const double dn = yn - q;
    l1 += w[i] * td[i] * td[i] / 2;             // L1 = mean w (R_1 - Q)^2
    ln += 0.5 * w[i] * dn * dn / 2;             // Ln = mean w 1/2 (R_n - Q)^2
    const double dq = (-2 * w[i] * td[i] - w[i] * dn) / 2;  // dL/dQ_i
    dw1 += dq * s[i];
    dw2 += dq * a[i];
    db += dq;
    actor_q += Q(s[i], Pi(s[i])) / 2;
    const double dpi = -kW2 / 2 * (1 - Pi(s[i]) * Pi(s[i]));  // d(-mean Q)/d(pre-tanh)
    du += dpi * s[i];
    dc += dpi;
    abs_td += std::abs(td[i]) / 2;
    mean_q += q / 2;
  }
  const double l2_critic = 0.5 * (kW1 * kW1 + kW2 * kW2), l2_actor = 0.5 * kU * kU;
  EXPECT_NEAR(m.l1, l1, 1e-4);
  EXPECT_NEAR(m.ln, ln, 1e-4);
  EXPECT_NEAR(m.critic_loss, l1 + ln + 0.01 * l2_critic, 1e-4);
  EXPECT_NEAR(m.actor_loss, -actor_q + 0.01 * l2_actor, 1e-5);
  EXPECT_NEAR(m.mean_abs_td, abs_td, 1e-5);
  EXPECT_NEAR(m.mean_q, mean_q, 1e-5);
  EXPECT_DOUBLE_EQ(m.demo_fraction, 0.5);
  EXPECT_NEAR(m.mean_grad_a, kW2, 1e-5);  // |grad_a Q| = w2 everywhere on the linear critic
  // Gradients of this update (Adam leaves them in grads()).
  const auto& gc = learner.mutable_critic().grads();
  EXPECT_NEAR(gc[0], dw1 + 0.01 * kW1, 1e-4);
  EXPECT_NEAR(gc[1], dw2 + 0.01 * kW2, 1e-4);
  EXPECT_NEAR(gc[2], db, 1e-4);  // biases carry no L2
  const auto& ga = learner.mutable_actor().grads();
  EXPECT_NEAR(ga[0], du + 0.01 * kU, 1e-5);
  EXPECT_NEAR(ga[1], dc, 1e-5);
  // p_i = delta_1^2 + lambda3 |grad_a Q|^2 + eps + eps_D (demos); grad_a Q = w2.
  ASSERT_EQ(priorities.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(priorities[static_cast<size_t>(i)], td[i] * td[i] + kW2 * kW2 + 1e-3 + 0.1 * demo[i], 1e-3) << i;
  }
  // Adam's first step moves each parameter by lr against its gradient's sign.
  EXPECT_NEAR(learner.critic().params()[0], kW1 - 1e-3 * (gc[0] > 0 ? 1 : -1), 1e-6);
}

// A critic non-linear in the action, Q(s, a) = v relu(w_s s + w_a a + b1) + b2
// (one hidden ReLU unit), so that grad_a Q at the stored action and at pi(s)
// differ: grad_a Q = v w_a where w_s s + w_a a + b1 > 0, else 0.
TEST(DdpgfdUpdate, PriorityTakesTheActionGradientAtTheStoredAction) {
  DdpgfdConfig c = HandConfig();
  c.critic_hidden = {1};
  DdpgfdLearner learner(c);
  constexpr float kWs = 1.0f, kWa = 2.0f, kV = 3.0f;
  learner.mutable_actor().params() << static_cast<float>(kU), static_cast<float>(kC);  // pi(s) = tanh(0.5 s + 0.1)
  learner.mutable_critic().params() << kWs, kWa, 0.0f, kV, 0.0f;  // W1 = [w_s w_a], b1, v, b2
  learner.SyncTargets();
  core::TransitionBatch b;
  b.Resize(1, 1, 2);
  // Both items reach the goal (no bootstrap): R_1 = r.
  b.s << 1.0f, -1.0f;
  b.a << -0.8f, 0.8f;
  b.r << 1.0f, 0.0f;
  b.s_next << 0.0f, 0.0f;
  b.done << 1.0f, 1.0f;
  b.n_step_return << 1.0f, 0.0f;
  b.s_n << 0.0f, 0.0f;
  b.gamma_n << 0.5f, 0.5f;
  b.n_step_done << 1.0f, 1.0f;
  b.is_demo << 1.0f, 0.0f;
  b.weight << 1.0f, 1.0f;
  std::vector<double> priorities;
  const UpdateMetrics m = learner.Update(b, &priorities);
  // Item 0: s = 1, a = -0.8: pre = 1 - 1.6 = -0.6 < 0, so Q = 0 and grad_a Q = 0
  //   (at pi(1) = tanh(0.6) = 0.537 the unit is on: it would be 6).
  //   p = (1 - 0)^2 + 0 + 1e-3 + 0.1 (a demonstration) = 1.101.
  // Item 1: s = -1, a = 0.8: pre = -1 + 1.6 = 0.6 > 0, so Q = 1.8 and grad_a Q = 6
  //   (at pi(-1) = tanh(-0.4) = -0.380 the unit is off: it would be 0).
  //   p = (0 - 1.8)^2 + 6^2 + 1e-3 = 39.241.
  ASSERT_EQ(priorities.size(), 2u);
  EXPECT_NEAR(priorities[0], 1.101, 1e-4);
  EXPECT_NEAR(priorities[1], 39.241, 1e-4);
  EXPECT_NEAR(m.mean_grad_a, (0.0 + 6.0) / 2, 1e-5);
}

// The behaviour-cloning term (not the paper's; DdpgfdConfig::bc_weight) on
// the linear critic, whose Q filter keeps a demonstration exactly where
// w2 (a - pi(s)) > 0, i.e. a > pi(s) (w2 = 2):
//   item 0, demo,  s = 1,  a = 0.9:  pi = tanh(0.6)  = 0.537 < a: kept;
//   item 1, demo,  s = -1, a = -0.9: pi = tanh(-0.4) = -0.380 > a: filtered out;
//   item 2, agent, s = 0,  a = 0.9:  never cloned.
// L_actor = -mean Q(s, pi) + bc_weight (1/B) sum_kept (pi - a)^2 + lambda2 L2;
// d/d(pre-tanh) of the BC term: bc_weight 2 (pi - a) (1 - pi^2) / B.
TEST(DdpgfdUpdate, BehaviourCloningOnTheDemonstrationsTheQFilterKeeps) {
  for (const bool filter : {true, false}) {
    DdpgfdConfig c = HandConfig();
    c.bc_weight = 0.5f;
    c.q_filter = filter;
    DdpgfdLearner learner(c);
    SetHandParams(learner);
    core::TransitionBatch b;
    b.Resize(1, 1, 3);
    b.s << 1.0f, -1.0f, 0.0f;
    b.a << 0.9f, -0.9f, 0.9f;
    b.r << 0.0f, 0.0f, 0.0f;
    b.s_next << 0.0f, 0.0f, 0.0f;
    b.done << 1.0f, 1.0f, 1.0f;
    b.n_step_return << 0.0f, 0.0f, 0.0f;
    b.s_n << 0.0f, 0.0f, 0.0f;
    b.gamma_n << 0.5f, 0.5f, 0.5f;
    b.n_step_done << 1.0f, 1.0f, 1.0f;
    b.is_demo << 1.0f, 1.0f, 0.0f;
    b.weight << 1.0f, 1.0f, 1.0f;
    const UpdateMetrics m = learner.Update(b, nullptr);

    const double s[] = {1, -1, 0}, a[] = {0.9, -0.9, 0.9};
    const bool cloned[] = {true, !filter, false};
    double actor_q = 0, bc = 0, du = 0, dc = 0;
    for (int i = 0; i < 3; ++i) {
      const double pi = Pi(s[i]);
      actor_q += Q(s[i], pi) / 3;
      double dpre = -kW2 / 3 * (1 - pi * pi);
      if (cloned[i]) {
        bc += (pi - a[i]) * (pi - a[i]) / 3;
        dpre += 0.5 * 2 * (pi - a[i]) * (1 - pi * pi) / 3;
      }
      du += dpre * s[i];
      dc += dpre;
    }
    EXPECT_NEAR(m.bc_loss, bc, 1e-6) << filter;
    EXPECT_DOUBLE_EQ(m.bc_kept, filter ? 0.5 : 1.0);
    EXPECT_NEAR(m.actor_loss, -actor_q + 0.5 * bc + 0.01 * 0.5 * kU * kU, 1e-5) << filter;
    const auto& ga = learner.mutable_actor().grads();
    EXPECT_NEAR(ga[0], du + 0.01 * kU, 1e-5) << filter;
    EXPECT_NEAR(ga[1], dc, 1e-5) << filter;
    // By hand: filter on, (0.537 - 0.9)^2 / 3 = 0.0439; off, + (-0.380 + 0.9)^2 / 3 = 0.1340.
    EXPECT_NEAR(m.bc_loss, filter ? 0.0439 : 0.1340, 1e-4) << filter;
  }
}

// With a half-life the behaviour-cloning weight halves every bc_halflife
// updates: at update k (k updates done before it) W = bc_weight 2^(-k / h).
// Update 3 of a learner with bc_weight 0.5, h = 1, from the hand parameters,
// has the gradients of a constant bc_weight 0.125 learner's first update.
TEST(DdpgfdUpdate, BehaviourCloningWeightHalvesEveryHalfLife) {
  DdpgfdConfig decaying = HandConfig();
  decaying.bc_weight = 0.5f;
  decaying.bc_halflife = 1.0;
  decaying.q_filter = false;
  decaying.target_period = 1000;
  DdpgfdConfig constant = decaying;
  constant.bc_weight = 0.125f;
  constant.bc_halflife = 0.0;
  DdpgfdLearner a(decaying), b(constant);
  SetHandParams(a);
  const auto batch = HandBatch();
  EXPECT_DOUBLE_EQ(a.Update(batch, nullptr).bc_weight, 0.5);
  EXPECT_DOUBLE_EQ(a.Update(batch, nullptr).bc_weight, 0.25);
  SetHandParams(a);  // the same parameters as b's: only the weight differs
  SetHandParams(b);
  const UpdateMetrics ma = a.Update(batch, nullptr), mb = b.Update(batch, nullptr);
  EXPECT_DOUBLE_EQ(ma.bc_weight, 0.125);
  EXPECT_DOUBLE_EQ(mb.bc_weight, 0.125);
  EXPECT_GT(ma.bc_loss, 0.0);
  EXPECT_EQ(a.mutable_actor().grads(), b.mutable_actor().grads());
  EXPECT_DOUBLE_EQ(ma.actor_loss, mb.actor_loss);
}

// Two critics (not the paper's; DdpgfdConfig::critics): critic 0 as above,
// critic 1 Q_1(s, a) = 2 s + 0.5 a - 1. Both regress on the same targets,
// which bootstrap from the smaller target critic:
//   item 0, s' = 2, pi = tanh(1.1) = 0.8005: Q_0 = 4.101, Q_1 = 3.400 -> Q_1;
//           s_n = 3, pi = tanh(1.6) = 0.9217: Q_0 = 5.343, Q_1 = 5.461 -> Q_0;
//   item 1 is terminal in both returns.
// The actor climbs the mean (Q_0 + Q_1) / 2: d/d(pre-tanh) = -(2 + 0.5)/2 (1 - pi^2) / B.
// The priorities are critic 0's.
TEST(DdpgfdUpdate, TwoCriticsBootstrapFromTheSmallerTargetAndTheActorClimbsTheirMean) {
  constexpr double kV1 = 2.0, kV2 = 0.5, kD = -1.0;
  auto Q1 = [&](double s, double a) { return kV1 * s + kV2 * a + kD; };
  DdpgfdConfig c = HandConfig();
  c.critics = 2;
  DdpgfdLearner learner(c);
  ASSERT_EQ(learner.critic_count(), 2);
  EXPECT_NE(learner.critic(0).params(), learner.critic(1).params()) << "each critic is initialised on its own";
  learner.mutable_actor().params() << static_cast<float>(kU), static_cast<float>(kC);
  learner.mutable_critic(0).params() << static_cast<float>(kW1), static_cast<float>(kW2), static_cast<float>(kB);
  learner.mutable_critic(1).params() << static_cast<float>(kV1), static_cast<float>(kV2), static_cast<float>(kD);
  learner.SyncTargets();
  std::vector<double> priorities;
  const UpdateMetrics m = learner.Update(HandBatch(), &priorities);

  const double gamma = 0.9, s[] = {1, -1}, a[] = {0.2, -0.4}, r[] = {0, 10}, s1[] = {2, 0}, done[] = {0, 1},
               rn[] = {0.5, 10}, sn[] = {3, 0}, gn[] = {0.5, 0.25}, nd[] = {0, 1}, w[] = {1, 0.5}, demo[] = {1, 0};
  double g0[3] = {0, 0, 0}, g1[3] = {0, 0, 0}, actor_q = 0, du = 0, dc = 0, l1 = 0, td0[2];
  for (int i = 0; i < 2; ++i) {
    const double y1 = r[i] + gamma * (1 - done[i]) * std::min(Q(s1[i], Pi(s1[i])), Q1(s1[i], Pi(s1[i])));
    const double yn = rn[i] + gn[i] * (1 - nd[i]) * std::min(Q(sn[i], Pi(sn[i])), Q1(sn[i], Pi(sn[i])));
    const double q0 = Q(s[i], a[i]), q1 = Q1(s[i], a[i]);
    td0[i] = y1 - q0;
    l1 += w[i] * td0[i] * td0[i] / 2;
    const double dq0 = (-2 * w[i] * (y1 - q0) - w[i] * (yn - q0)) / 2;
    const double dq1 = (-2 * w[i] * (y1 - q1) - w[i] * (yn - q1)) / 2;
    const double in[3] = {s[i], a[i], 1.0};
    for (int j = 0; j < 3; ++j) {
      g0[j] += dq0 * in[j];
      g1[j] += dq1 * in[j];
    }
    actor_q += (Q(s[i], Pi(s[i])) + Q1(s[i], Pi(s[i]))) / 2 / 2;
    const double dpi = -(kW2 + kV2) / 2 / 2 * (1 - Pi(s[i]) * Pi(s[i]));
    du += dpi * s[i];
    dc += dpi;
  }
  // Item 0's 1-step target by hand: 0.9 * 3.400 = 3.060 (critic 1's), not 0.9 * 4.101.
  EXPECT_NEAR(td0[0], 3.0603 - Q(1, 0.2), 1e-3);
  EXPECT_NEAR(m.l1, l1, 1e-4);
  EXPECT_NEAR(m.actor_loss, -actor_q + 0.01 * 0.5 * kU * kU, 1e-5);
  const auto& gc0 = learner.mutable_critic(0).grads();
  EXPECT_NEAR(gc0[0], g0[0] + 0.01 * kW1, 1e-4);
  EXPECT_NEAR(gc0[1], g0[1] + 0.01 * kW2, 1e-4);
  EXPECT_NEAR(gc0[2], g0[2], 1e-4);
  const auto& gc1 = learner.mutable_critic(1).grads();
  EXPECT_NEAR(gc1[0], g1[0] + 0.01 * kV1, 1e-4);
  EXPECT_NEAR(gc1[1], g1[1] + 0.01 * kV2, 1e-4);
  EXPECT_NEAR(gc1[2], g1[2], 1e-4);
  const auto& ga = learner.mutable_actor().grads();
  EXPECT_NEAR(ga[0], du + 0.01 * kU, 1e-5);
  EXPECT_NEAR(ga[1], dc, 1e-5);
  ASSERT_EQ(priorities.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(priorities[static_cast<size_t>(i)], td0[i] * td0[i] + kW2 * kW2 + 1e-3 + 0.1 * demo[i], 1e-3) << i;
  }
  // Both targets follow their own critic on schedule (N' = 2).
  learner.Update(HandBatch(), nullptr);
  EXPECT_EQ(learner.target_critic(0).params(), learner.critic(0).params());
  EXPECT_EQ(learner.target_critic(1).params(), learner.critic(1).params());
  EXPECT_NE(learner.critic(0).params(), learner.critic(1).params());
}

TEST(DdpgfdUpdate, TargetsReplacedEveryNPrimeUpdates) {
  DdpgfdLearner learner(HandConfig());  // N' = 2
  SetHandParams(learner);
  const auto batch = HandBatch();
  const nn::Vector initial = learner.target_critic().params();
  learner.Update(batch, nullptr);
  EXPECT_EQ(learner.target_critic().params(), initial);  // not yet
  EXPECT_NE(learner.critic().params(), initial);
  learner.Update(batch, nullptr);
  EXPECT_EQ(learner.target_critic().params(), learner.critic().params());
  EXPECT_EQ(learner.target_actor().params(), learner.actor().params());
}

TEST(DdpgfdUpdate, SoftTargetsMoveByTau) {
  DdpgfdConfig c = HandConfig();
  c.tau = 0.25f;
  DdpgfdLearner learner(c);
  SetHandParams(learner);
  const nn::Vector before = learner.target_critic().params();
  learner.Update(HandBatch(), nullptr);
  const nn::Vector expected = 0.75f * before + 0.25f * learner.critic().params();
  EXPECT_TRUE(learner.target_critic().params().isApprox(expected, 1e-6f));
}

TEST(DdpgfdUpdate, TerminalStatesDoNotBootstrap) {
  DdpgfdConfig c = HandConfig();
  c.lambda2 = 0.0f;
  DdpgfdLearner learner(c);
  SetHandParams(learner);
  auto batch = HandBatch();
  // Only item 1 (terminal in both returns) matters: its targets are just r and R_n.
  batch.weight << 0.0f, 1.0f;
  const UpdateMetrics m = learner.Update(batch, nullptr);
  const double q = Q(-1, -0.4);
  EXPECT_NEAR(m.l1, (10 - q) * (10 - q) / 2, 1e-4);
  EXPECT_NEAR(m.ln, 0.5 * (10 - q) * (10 - q) / 2, 1e-4);
}

// learner.target_clip on the critic Q(s, a) = 4 s (grad_a Q = 0, so each
// priority is delta_1^2 + eps (+ eps_D)), HandBatch's weights made 1 and its
// item 1 not terminal, s' and s_n chosen so that targets fall on both sides of
// the bounds. Sparse, gamma 0.9: bounds [0, 10].
//   item 0: R_1 = 0 + 0.9 Q'(3) = 10.8 -> 10;  R_n = 0.5 + 0.5 Q'(4) = 8.5 (inside);  Q(s, a) = 4
//   item 1: R_1 = 0 + 0.9 Q'(-1) = -3.6 -> 0;  R_n = 0 + 0.25 Q'(-2) = -2 -> 0;      Q(s, a) = -4
// Shaped, gamma 0.8: bounds [0, 1 / 0.2] = [0, 5]; R_1 = 9.6 -> 5 and -3.2 -> 0, R_n = 8.5 -> 5 and -2 -> 0.
TEST(DdpgfdUpdate, TargetClipBoundsBothTargetsByTheReturnsTheRewardAllows) {
  auto batch = HandBatch();
  batch.r << 0.0f, 0.0f;
  batch.s_next << 3.0f, -1.0f;
  batch.done << 0.0f, 0.0f;
  batch.n_step_return << 0.5f, 0.0f;
  batch.s_n << 4.0f, -2.0f;
  batch.n_step_done << 0.0f, 0.0f;
  batch.weight << 1.0f, 1.0f;
  struct Case {
    bool clip;
    core::RewardKind reward;
    float gamma;
    double y1[2], yn[2];
  };
  const Case cases[] = {
      {false, core::RewardKind::kSparse, 0.9f, {10.8, -3.6}, {8.5, -2.0}},  // the paper's: no clip
      {true, core::RewardKind::kSparse, 0.9f, {10.0, 0.0}, {8.5, 0.0}},
      {true, core::RewardKind::kShaped, 0.8f, {5.0, 0.0}, {5.0, 0.0}},
  };
  const double q[] = {4.0, -4.0}, demo[] = {1, 0};
  for (const Case& k : cases) {
    DdpgfdConfig c = HandConfig();
    c.target_clip = k.clip;
    c.reward = k.reward;
    c.gamma = k.gamma;
    DdpgfdLearner learner(c);
    learner.mutable_actor().params() << 0.5f, 0.1f;
    learner.mutable_critic().params() << 4.0f, 0.0f, 0.0f;
    learner.SyncTargets();
    std::vector<double> priorities;
    const UpdateMetrics m = learner.Update(batch, &priorities);
    double l1 = 0, ln = 0;
    for (int i = 0; i < 2; ++i) {
      l1 += (k.y1[i] - q[i]) * (k.y1[i] - q[i]) / 2;        // L1 = mean (R_1 - Q)^2
      ln += 0.5 * (k.yn[i] - q[i]) * (k.yn[i] - q[i]) / 2;  // Ln = mean 1/2 (R_n - Q)^2
      EXPECT_NEAR(priorities[static_cast<size_t>(i)], (k.y1[i] - q[i]) * (k.y1[i] - q[i]) + 1e-3 + 0.1 * demo[i], 1e-4)
          << "clip " << k.clip << " gamma " << k.gamma << " item " << i;
    }
    EXPECT_NEAR(m.l1, l1, 1e-4) << "clip " << k.clip << " gamma " << k.gamma;
    EXPECT_NEAR(m.ln, ln, 1e-4) << "clip " << k.clip << " gamma " << k.gamma;
  }
}

// A run is reproducible only if its numbers do not depend on where malloc
// placed the learner: the same learner built eight times, each in new memory
// after a block of another size takes the same three updates to the same
// bits, at every kernel level this CPU runs. (Under AVX2 and AVX-512 the
// actor's Adam step once changed with its parameters' address mod 32.)
// learner.reset_every (not the paper's): after N, 2N, ... updates, up to
// `resets` of them, the actor and both critics start again from
// initialisations that do not depend on the data seen (two learners fed
// different batches coincide right after a reset), with fresh optimisers (the
// same batch then moves both alike, which Adam's moments from two histories
// would not), targets copying them; no reset past the count.
TEST(DdpgfdUpdate, ResetsStartTheNetworksAgainEveryNUpdatesUpToTheirCount) {
  DdpgfdConfig c = HandConfig();
  c.actor_hidden = {4};
  c.critic_hidden = {4};
  c.critics = 2;
  c.target_period = 1000;  // targets equal the networks only where a reset put them there
  c.reset_every = 3;
  c.resets = 2;
  DdpgfdConfig off = c;
  off.reset_every = 0;
  off.resets = 0;
  DdpgfdLearner a(c), b(c), never(off);
  const nn::Vector first_init = a.actor().params();
  const core::TransitionBatch batch_a = HandBatch();
  core::TransitionBatch batch_b = HandBatch();
  batch_b.s *= -2.0f;
  batch_b.a *= -1.0f;
  std::vector<double> p;
  auto updates = [&](int n, const core::TransitionBatch& for_b) {
    for (int k = 0; k < n; ++k) {
      a.Update(batch_a, &p);
      b.Update(for_b, &p);
      never.Update(batch_a, &p);
    }
  };
  auto same_networks = [](const DdpgfdLearner& x, const DdpgfdLearner& y) {
    bool same = x.actor().params() == y.actor().params();
    for (int k = 0; k < x.critic_count(); ++k) same = same && x.critic(k).params() == y.critic(k).params();
    return same;
  };
  auto targets_are_networks = [](const DdpgfdLearner& x) {
    bool same = x.target_actor().params() == x.actor().params();
    for (int k = 0; k < x.critic_count(); ++k) same = same && x.target_critic(k).params() == x.critic(k).params();
    return same;
  };

  updates(2, batch_b);
  EXPECT_EQ(a.resets_done(), 0);
  EXPECT_FALSE(same_networks(a, b));      // different data, different networks
  EXPECT_TRUE(same_networks(a, never));   // no reset yet: the learner without them
  EXPECT_FALSE(targets_are_networks(a));

  updates(1, batch_b);  // update 3: the first reset
  EXPECT_EQ(a.resets_done(), 1);
  EXPECT_TRUE(same_networks(a, b));
  EXPECT_TRUE(targets_are_networks(a));
  EXPECT_NE(a.actor().params(), first_init);  // an initialisation of its own, not the first one again
  EXPECT_FALSE(same_networks(a, never));
  EXPECT_EQ(a.actor_optimizer().steps(), 0);
  EXPECT_EQ(a.critic_optimizer(1).steps(), 0);
  const nn::Vector first_reset = a.actor().params();

  updates(1, batch_a);  // the same batch from fresh optimisers: the same step
  EXPECT_TRUE(same_networks(a, b));
  updates(1, batch_b);
  EXPECT_FALSE(same_networks(a, b));
  updates(1, batch_b);  // update 6: the second reset
  EXPECT_EQ(a.resets_done(), 2);
  EXPECT_TRUE(same_networks(a, b));
  EXPECT_TRUE(targets_are_networks(a));
  EXPECT_NE(a.actor().params(), first_reset);

  updates(3, batch_b);  // update 9: past the count, no third reset
  EXPECT_EQ(a.resets_done(), 2);
  EXPECT_FALSE(same_networks(a, b));
  EXPECT_FALSE(targets_are_networks(a));
  EXPECT_EQ(a.actor_optimizer().steps(), 3);
}

// learner.reset_keep: shrink and perturb. At the reset each network is
// keep * (what it had learned) + (1 - keep) * (the fresh network a full reset
// gives): read off a learner without resets and one with full resets, both fed
// the same batches.
TEST(DdpgfdUpdate, ResetKeepMixesTheLearnedAndTheFreshNetworks) {
  DdpgfdConfig c = HandConfig();
  c.actor_hidden = {4};
  c.critic_hidden = {4};
  c.reset_every = 2;
  c.resets = 1;
  DdpgfdConfig off = c, keep = c;
  off.reset_every = 0;
  off.resets = 0;
  keep.reset_keep = 0.25f;
  DdpgfdLearner full(c), never(off), shrunk(keep);
  const core::TransitionBatch batch = HandBatch();
  std::vector<double> p;
  for (int k = 0; k < 2; ++k) {  // update 2: the reset
    full.Update(batch, &p);
    never.Update(batch, &p);
    shrunk.Update(batch, &p);
  }
  const nn::Vector actor = 0.25f * never.actor().params() + 0.75f * full.actor().params();
  const nn::Vector critic = 0.25f * never.critic().params() + 0.75f * full.critic().params();
  ASSERT_EQ(shrunk.actor().params().size(), actor.size());
  for (Eigen::Index i = 0; i < actor.size(); ++i) EXPECT_NEAR(shrunk.actor().params()[i], actor[i], 1e-6f) << i;
  for (Eigen::Index i = 0; i < critic.size(); ++i) EXPECT_NEAR(shrunk.critic().params()[i], critic[i], 1e-6f) << i;
  EXPECT_EQ(shrunk.target_actor().params(), shrunk.actor().params());
  EXPECT_EQ(shrunk.actor_optimizer().steps(), 0);
  EXPECT_GT((shrunk.actor().params() - never.actor().params()).norm(), 0.01f);  // not a no-op
}

TEST(DdpgfdUpdate, TheSameBitsWhereverTheHeapPutsTheLearner) {
  core::TransitionBatch b;
  b.Resize(2, 2, 64);
  // Resize leaves the columns uninitialised: a NaN left in `done` made the
  // test fail at random (NaN parameters never compare equal).
  b.done.setZero();
  b.n_step_done.setZero();
  b.is_demo.setZero();
  for (int i = 0; i < 64; ++i) {
    const auto x = static_cast<float>(i);
    b.s.col(i) << std::sin(x), std::cos(x);
    b.s_next.col(i) << std::sin(x + 1), std::cos(x + 1);
    b.s_n.col(i) << std::sin(x + 5), std::cos(x + 5);
    b.a.col(i) << std::tanh(std::sin(3 * x)), std::tanh(std::cos(2 * x));
    b.r[i] = i % 9 == 0 ? 1.0f : 0.0f;
    b.n_step_return[i] = b.r[i];
    b.gamma_n[i] = 0.5f;
    b.weight[i] = 1.0f;
  }
  for (const nn::IsaLevel& level : nn::IsaLevels()) {
    if (!level.runnable) continue;
    std::vector<std::vector<char>> heap;
    std::vector<std::unique_ptr<DdpgfdLearner>> learners;  // kept: each one gets new memory
    std::set<uintptr_t> placements;  // address mod 64 of the actor's parameters
    nn::Vector want_actor, want_critic;
    for (int state = 0; state < 8; ++state) {
      heap.emplace_back(static_cast<size_t>(16 * state + 8));
      DdpgfdConfig c;
      c.obs_dim = 2;
      c.act_dim = 2;
      c.actor_hidden = c.critic_hidden = {64, 64};
      c.kernels = level.kernels->name;
      DdpgfdLearner& l = *learners.emplace_back(std::make_unique<DdpgfdLearner>(c));
      placements.insert(reinterpret_cast<uintptr_t>(l.actor().params().data()) % 64);
      std::vector<double> priorities;
      for (int u = 0; u < 3; ++u) l.Update(b, &priorities);
      if (state == 0) {
        want_actor = l.actor().params();
        want_critic = l.critic().params();
      } else {
        EXPECT_TRUE(l.actor().params() == want_actor) << level.kernels->name << ", heap state " << state;
        EXPECT_TRUE(l.critic().params() == want_critic) << level.kernels->name << ", heap state " << state;
      }
    }
    EXPECT_GE(placements.size(), 2u) << "the heap states did not move the learner: the test would see nothing";
  }
  nn::SelectKernels("auto");
}

// The message of Validate() for HandConfig() with one field changed ("" if it passes).
template <typename Edit>
std::string ValidationError(Edit edit) {
  DdpgfdConfig c = HandConfig();
  edit(c);
  try {
    c.Validate();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(DdpgfdConfig, BadValuesNameTheField) {
  EXPECT_NE(ValidationError([](DdpgfdConfig& c) { c.gamma = 1.5f; }).find("learner.gamma"), std::string::npos);
  EXPECT_NE(ValidationError([](DdpgfdConfig& c) { c.bc_weight = -0.1f; }).find("learner.bc_weight"), std::string::npos);
  EXPECT_NE(ValidationError([](DdpgfdConfig& c) { c.bc_halflife = -1.0; }).find("learner.bc_halflife"),
            std::string::npos);
  for (const int critics : {0, 3}) {
    EXPECT_NE(ValidationError([&](DdpgfdConfig& c) { c.critics = critics; }).find("learner.critics"), std::string::npos)
        << critics;
  }
  EXPECT_EQ(ValidationError([](DdpgfdConfig& c) { c.critics = 2; }), "");
  EXPECT_NE(ValidationError([](DdpgfdConfig& c) { c.reset_every = -1; }).find("learner.reset_every"),
            std::string::npos);
  EXPECT_NE(ValidationError([](DdpgfdConfig& c) { c.resets = -1; }).find("learner.resets"), std::string::npos);
  for (const float keep : {-0.1f, 1.0f}) {
    EXPECT_NE(ValidationError([&](DdpgfdConfig& c) { c.reset_keep = keep; }).find("learner.reset_keep"),
              std::string::npos)
        << keep;
  }
  EXPECT_NE(ValidationError([](DdpgfdConfig& c) { c.resets = 2; }).find("needs learner.reset_every"),
            std::string::npos);
  EXPECT_EQ(ValidationError([](DdpgfdConfig& c) {
              c.reset_every = 10;
              c.resets = 2;
            }),
            "");
  // Shaped returns reach 1 / (1 - gamma): no bound at gamma 1; sparse ones stop at 10 whatever gamma.
  EXPECT_NE(ValidationError([](DdpgfdConfig& c) {
              c.target_clip = true;
              c.reward = core::RewardKind::kShaped;
              c.gamma = 1.0f;
            }).find("learner.target_clip"),
            std::string::npos);
  EXPECT_EQ(ValidationError([](DdpgfdConfig& c) {
              c.target_clip = true;
              c.gamma = 1.0f;
            }),
            "");
}

}  // namespace
}  // namespace ddpgfd::learner
