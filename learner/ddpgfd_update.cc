#include "learner/ddpgfd_update.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/seed.h"
#include "nn/isa_kernels.h"

namespace ddpgfd::learner {

void DdpgfdConfig::Validate() const {
  if (obs_dim <= 0) throw StartupError("learner.obs_dim: must be > 0");
  if (act_dim <= 0) throw StartupError("learner.act_dim: must be > 0");
  ValidateHyperparameters();
}

void DdpgfdConfig::ValidateHyperparameters() const {
  auto positive = [](float v, const char* key) {
    if (!(v > 0.0f)) throw StartupError(std::string(key) + ": must be > 0");
  };
  positive(actor_lr, "learner.actor_lr");
  positive(critic_lr, "learner.critic_lr");
  if (!(gamma > 0.0f && gamma <= 1.0f)) throw StartupError("learner.gamma: must be in (0, 1]");
  if (lambda1 < 0.0f) throw StartupError("learner.lambda1: must be >= 0");
  if (lambda2 < 0.0f) throw StartupError("learner.lambda2: must be >= 0");
  if (lambda3 < 0.0f) throw StartupError("learner.lambda3: must be >= 0");
  positive(eps, "learner.eps");
  if (eps_demo < 0.0f) throw StartupError("learner.eps_demo: must be >= 0");
  if (target_period < 1) throw StartupError("learner.target_period: must be >= 1");
  if (!(tau >= 0.0f && tau <= 1.0f)) throw StartupError("learner.tau: must be in [0, 1]");
  if (!(bc_weight >= 0.0f && std::isfinite(bc_weight))) throw StartupError("learner.bc_weight: must be >= 0");
  if (!(bc_halflife >= 0.0 && std::isfinite(bc_halflife))) throw StartupError("learner.bc_halflife: must be >= 0");
  if (critics != 1 && critics != 2) throw StartupError("learner.critics: must be 1 or 2");
  if (reset_every < 0) throw StartupError("learner.reset_every: must be >= 0");
  if (resets < 0) throw StartupError("learner.resets: must be >= 0");
  if (resets > 0 && reset_every == 0) throw StartupError("learner.resets: needs learner.reset_every > 0");
  if (!(reset_keep >= 0.0f && reset_keep < 1.0f)) throw StartupError("learner.reset_keep: must be in [0, 1)");
  if (target_clip && !std::isfinite(core::PossibleReturns(reward, gamma).hi)) {
    throw StartupError("learner.target_clip: the " + std::string(core::Name(reward)) +
                       " reward's returns have no upper bound at learner.gamma 1 (clip needs gamma < 1)");
  }
  if (const std::string problem = nn::KernelsChoiceProblem(kernels); !problem.empty()) {
    throw StartupError("learner.kernels: " + problem);
  }
  nn::CheckLayerWidths(actor_hidden, "hidden", 0);
  nn::CheckLayerWidths(critic_hidden, "hidden", 0);
}

nn::MlpSpec DdpgfdLearner::ActorSpec(const DdpgfdConfig& c) {
  nn::MlpSpec spec;
  spec.sizes.push_back(c.obs_dim);
  spec.sizes.insert(spec.sizes.end(), c.actor_hidden.begin(), c.actor_hidden.end());
  spec.sizes.push_back(c.act_dim);
  spec.output = nn::Activation::kTanh;
  return spec;
}

nn::MlpSpec DdpgfdLearner::CriticSpec(const DdpgfdConfig& c) {
  nn::MlpSpec spec;
  spec.sizes.push_back(c.obs_dim + c.act_dim);
  spec.sizes.insert(spec.sizes.end(), c.critic_hidden.begin(), c.critic_hidden.end());
  spec.sizes.push_back(1);
  spec.output = nn::Activation::kLinear;
  spec.hidden_layer_norm = c.critic_layer_norm;
  return spec;
}

DdpgfdLearner::Critic::Critic(const nn::MlpSpec& spec, uint64_t seed, float lr)
    : net(spec, seed), target(net), adam(net.params().size(), {lr}) {}

DdpgfdLearner::DdpgfdLearner(const DdpgfdConfig& config)
    : config_((config.Validate(), config)),
      actor_(ActorSpec(config_), DeriveSeed(config_.seed, "actor-init")),
      target_actor_(actor_),
      actor_adam_(actor_.params().size(), {config_.actor_lr}),
      target_bounds_(core::PossibleReturns(config_.reward, config_.gamma)) {
  // Critic 0 keeps the one critic's seed: a 1-critic learner is what it was.
  critics_.reserve(static_cast<size_t>(config_.critics));
  critics_.emplace_back(CriticSpec(config_), DeriveSeed(config_.seed, "critic-init"), config_.critic_lr);
  for (int k = 1; k < config_.critics; ++k) {
    critics_.emplace_back(CriticSpec(config_), DeriveSeed(config_.seed, "critic-init-" + std::to_string(k)),
                          config_.critic_lr);
  }
  if (config_.kernels != "auto") nn::SelectKernels(config_.kernels);  // checked by Validate
}

int DdpgfdLearner::resets_done() const {
  if (config_.reset_every <= 0) return 0;
  return static_cast<int>(std::min<int64_t>(config_.resets, updates_ / config_.reset_every));
}

void DdpgfdLearner::ResetNetworks(int k) {
  const std::string tag = "-reset-" + std::to_string(k);
  // theta <- keep theta + (1 - keep) theta_fresh: SoftUpdateFrom with tau = 1 - keep.
  const float fresh_share = 1.0f - config_.reset_keep;
  actor_.SoftUpdateFrom(nn::Mlp(ActorSpec(config_), DeriveSeed(config_.seed, "actor-init" + tag)), fresh_share);
  actor_adam_ = nn::Adam(actor_.params().size(), {config_.actor_lr});
  for (size_t i = 0; i < critics_.size(); ++i) {
    Critic& c = critics_[i];
    c.net.SoftUpdateFrom(nn::Mlp(CriticSpec(config_), DeriveSeed(config_.seed, "critic-init-" + std::to_string(i) + tag)),
                         fresh_share);
    c.adam = nn::Adam(c.net.params().size(), {config_.critic_lr});
  }
  SyncTargets();
}

void DdpgfdLearner::SyncTargets() {
  target_actor_.CopyFrom(actor_);
  for (Critic& c : critics_) c.target.CopyFrom(c.net);
}

void DdpgfdLearner::Act(const float* obs, float* action) {
  const auto& out = actor_.Forward(Eigen::Map<const nn::Matrix>(obs, config_.obs_dim, 1), act_ws_);
  for (int i = 0; i < config_.act_dim; ++i) action[i] = out(i, 0);
}

void DdpgfdLearner::TargetValue(const nn::Matrix& s_next, nn::Vector& into) {
  const int obs = config_.obs_dim, act = config_.act_dim;
  target_in_.resize(obs + act, s_next.cols());
  target_in_.topRows(obs) = s_next;
  target_in_.bottomRows(act) = target_actor_.Forward(s_next, target_actor_ws_);
  into = critics_[0].target.Forward(target_in_, critics_[0].target_ws).row(0).transpose();
  for (size_t k = 1; k < critics_.size(); ++k) {  // clipped double Q: the smaller estimate
    target_k_ = critics_[k].target.Forward(target_in_, critics_[k].target_ws).row(0).transpose();
    into = into.cwiseMin(target_k_);
  }
}

// L = mean_i w_i [ delta1^2 + lambda1 * 0.5 deltan^2 ] + lambda2 * L2reg(Q)
// (L1 and Ln exactly as the paper writes them), for critic k at [s; a] in
// critic_in_.
void DdpgfdLearner::CriticLoss(int k, const core::TransitionBatch& batch, UpdateMetrics& m) {
  const int B = batch.size();
  Critic& c = critics_[static_cast<size_t>(k)];
  const nn::Matrix& q = c.net.Forward(critic_in_, c.ws);
  if (k == 0) q_stored_ = q.row(0).transpose();  // Q(s, a) at the stored actions: the Q filter's reference
  dq_.resize(1, B);
  const float inv_b = 1.0f / static_cast<float>(B);
  double l1 = 0.0, ln = 0.0;
  for (int i = 0; i < B; ++i) {
    const float w = batch.weight[i];
    const float d1 = target_q1_[i] - q(0, i);  // delta_1 = R_1 - Q(s, a)
    if (k == 0) td1_[i] = d1;
    l1 += w * d1 * d1;
    float g = -2.0f * w * d1;  // dL1/dQ
    if (config_.use_n_step) {
      const float dn = target_qn_[i] - q(0, i);
      ln += 0.5 * w * dn * dn;
      g += -config_.lambda1 * w * dn;  // d(lambda1 Ln)/dQ
    }
    dq_(0, i) = g * inv_b;
  }
  c.net.ZeroGrads();
  c.net.Backward(dq_, c.ws, /*accumulate_params=*/true, /*input_grad=*/false);
  c.net.AddL2Grad(config_.lambda2);
  if (k != 0) return;
  m.l1 = l1 * inv_b;
  m.ln = ln * inv_b;
  m.mean_q = q.mean();
  m.mean_abs_td = td1_.cwiseAbs().mean();
  m.critic_loss = m.l1 + config_.lambda1 * m.ln + config_.lambda2 * c.net.L2Norm2Half();
}

UpdateMetrics DdpgfdLearner::Update(const core::TransitionBatch& batch, std::vector<double>* priorities,
                                    bool update_actor) {
  const int B = batch.size();
  const int act = config_.act_dim;
  UpdateMetrics m;
  m.demo_fraction = batch.is_demo.mean();

  // Targets. 1-step: R_1 = r + gamma Q'(s', pi'(s')), no bootstrap past a terminal s'.
  TargetValue(batch.s_next, target_q1_);
  target_q1_ = batch.r + config_.gamma * (1.0f - batch.done.array()).matrix().cwiseProduct(target_q1_);
  // n-step: R_n = sum_i gamma^i r_i + gamma^n Q'(s_n, pi'(s_n)), no bootstrap past a terminal.
  if (config_.use_n_step) {
    TargetValue(batch.s_n, target_qn_);
    target_qn_ = batch.n_step_return +
                 batch.gamma_n.cwiseProduct((1.0f - batch.n_step_done.array()).matrix()).cwiseProduct(target_qn_);
  }
  // Not the paper's (learner.target_clip): no target above or below what any return can be.
  if (config_.target_clip) {
    target_q1_ = target_q1_.cwiseMax(target_bounds_.lo).cwiseMin(target_bounds_.hi);
    if (config_.use_n_step) target_qn_ = target_qn_.cwiseMax(target_bounds_.lo).cwiseMin(target_bounds_.hi);
  }

  // Critics, each on the same targets (the metrics are critic 0's).
  critic_in_.resize(config_.obs_dim + act, B);
  critic_in_.topRows(config_.obs_dim) = batch.s;
  critic_in_.bottomRows(act) = batch.a;
  td1_.resize(B);
  for (int k = 0; k < critic_count(); ++k) CriticLoss(k, batch, m);
  // For the priorities: grad_a Q(s_i, a_i) at the stored action, as the paper
  // writes it -- one more backward pass of critic 0 at the same forward
  // (output gradient 1 per item), before anything steps.
  Critic& c0 = critics_[0];
  if (priorities != nullptr) {
    dq_.setOnes();
    c0.net.Backward(dq_, c0.ws, /*accumulate_params=*/false);
    grad_a_ = c0.ws.input_grad.bottomRows(act);
    m.mean_grad_a = grad_a_.colwise().norm().mean();
  }

  // Actor: L = -mean_i Q(s_i, pi(s_i)) + lambda2 L2reg(pi), Q the mean of the
  // critics; the gradient flows through the critics' inputs (their parameters
  // are not touched). Both losses use the parameters of this update's start;
  // all networks then step.
  // Unweighted by the importance weights (a choice; the paper says only
  // "updates to the network are weighted"): the weights undo the sampling
  // bias of the critic's regression targets; the actor climbs Q on whatever
  // states the batch holds, and weighting it would mostly shrink its step on
  // the demonstrations, which ε_D makes the most sampled. Not measured.
  critic_in_.bottomRows(act) = actor_.Forward(batch.s, actor_ws_);
  const float share = 1.0f / static_cast<float>(critic_count());
  m.actor_loss = config_.lambda2 * actor_.L2Norm2Half();
  for (int k = critic_count() - 1; k >= 0; --k) {  // critic 0 last: its Q(s, pi(s)) is the Q filter's
    Critic& c = critics_[static_cast<size_t>(k)];
    const nn::Matrix& q_pi = c.net.Forward(critic_in_, c.ws);
    m.actor_loss -= share * q_pi.mean();
    dq_.setConstant(-share / static_cast<float>(B));
    c.net.Backward(dq_, c.ws, /*accumulate_params=*/false);
    if (k == critic_count() - 1) {
      dpi_ = c.ws.input_grad.bottomRows(act);  // dL/da = -grad_a Q / B
    } else {
      dpi_ += c.ws.input_grad.bottomRows(act);
    }
  }
  if (config_.bc_weight > 0.0f) AddBehaviourCloning(batch, c0.ws.post.back(), m);
  actor_.ZeroGrads();
  actor_.Backward(dpi_, actor_ws_, /*accumulate_params=*/true, /*input_grad=*/false);
  actor_.AddL2Grad(config_.lambda2);
  for (Critic& c : critics_) c.adam.Step(c.net.params(), c.net.grads());
  if (update_actor) actor_adam_.Step(actor_.params(), actor_.grads());

  // Priorities: p_i = delta_1^2 + lambda3 |grad_a Q(s_i, a_i)|^2 + eps (+ eps_D).
  if (priorities != nullptr) {
    priorities->resize(static_cast<size_t>(B));
    for (int i = 0; i < B; ++i) {
      const double grad_a_sq = static_cast<double>(grad_a_.col(i).squaredNorm());
      (*priorities)[static_cast<size_t>(i)] = td1_[i] * td1_[i] + config_.lambda3 * grad_a_sq + config_.eps +
                                               (batch.is_demo[i] > 0.5f ? config_.eps_demo : 0.0f);
    }
  }

  // Target networks: replaced every N' updates, or soft-updated every update.
  ++updates_;
  if (config_.tau > 0.0f) {
    target_actor_.SoftUpdateFrom(actor_, config_.tau);
    for (Critic& c : critics_) c.target.SoftUpdateFrom(c.net, config_.tau);
  } else if (updates_ % config_.target_period == 0) {
    SyncTargets();
  }
  // Not the paper's (learner.reset_every): start the networks again, keeping the data.
  if (config_.reset_every > 0 && updates_ % config_.reset_every == 0 && updates_ / config_.reset_every <= config_.resets) {
    ResetNetworks(static_cast<int>(updates_ / config_.reset_every));
  }
  return m;
}

// Not the paper's (DdpgfdConfig::bc_weight): L_BC = (1/B) sum_{i demo, kept}
// |pi(s_i) - a_i|^2, kept where Q(s_i, a_i) > Q(s_i, pi(s_i)) under the Q
// filter; its gradient 2 W (pi(s_i) - a_i) / B joins dL/da, W = bc_weight, or
// bc_weight 2^(-updates / bc_halflife) with a half-life.
void DdpgfdLearner::AddBehaviourCloning(const core::TransitionBatch& batch, const nn::Matrix& q_pi, UpdateMetrics& m) {
  const int B = batch.size();
  const nn::Matrix& pi = actor_ws_.post.back();  // this update's pi(s), from the forward above
  m.bc_weight = config_.bc_halflife > 0.0
                    ? config_.bc_weight * std::exp2(-static_cast<double>(updates_) / config_.bc_halflife)
                    : config_.bc_weight;
  const auto scale = static_cast<float>(2.0 * m.bc_weight / B);
  double bc = 0.0;
  int demos = 0, kept = 0;
  for (int i = 0; i < B; ++i) {
    if (batch.is_demo[i] <= 0.5f) continue;
    ++demos;
    if (config_.q_filter && !(q_stored_[i] > q_pi(0, i))) continue;
    ++kept;
    bc += (pi.col(i) - batch.a.col(i)).squaredNorm();
    dpi_.col(i) += scale * (pi.col(i) - batch.a.col(i));
  }
  m.bc_loss = bc / B;
  m.bc_kept = demos > 0 ? static_cast<double>(kept) / demos : 0.0;
  m.actor_loss += m.bc_weight * m.bc_loss;
}

double DdpgfdLearner::BehaviourCloningStep(const core::TransitionBatch& batch) {
  const int B = batch.size();
  const nn::Matrix& pi = actor_.Forward(batch.s, actor_ws_);
  dpi_ = (pi - batch.a) * (2.0f / static_cast<float>(B));  // d/dpi of mean |pi - a|^2
  const double loss = (pi - batch.a).colwise().squaredNorm().mean() + config_.lambda2 * actor_.L2Norm2Half();
  actor_.ZeroGrads();
  actor_.Backward(dpi_, actor_ws_, /*accumulate_params=*/true, /*input_grad=*/false);
  actor_.AddL2Grad(config_.lambda2);
  actor_adam_.Step(actor_.params(), actor_.grads());
  ++updates_;
  return loss;
}

}  // namespace ddpgfd::learner
