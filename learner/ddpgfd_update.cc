#include "learner/ddpgfd_update.h"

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

DdpgfdLearner::DdpgfdLearner(const DdpgfdConfig& config)
    : config_((config.Validate(), config)),
      actor_(ActorSpec(config_), DeriveSeed(config_.seed, "actor-init")),
      critic_(CriticSpec(config_), DeriveSeed(config_.seed, "critic-init")),
      target_actor_(actor_),
      target_critic_(critic_),
      actor_adam_(actor_.params().size(), {config_.actor_lr}),
      critic_adam_(critic_.params().size(), {config_.critic_lr}) {
  if (config_.kernels != "auto") nn::SelectKernels(config_.kernels);  // checked by Validate
}

void DdpgfdLearner::SyncTargets() {
  target_actor_.CopyFrom(actor_);
  target_critic_.CopyFrom(critic_);
}

void DdpgfdLearner::Act(const float* obs, float* action) {
  const auto& out = actor_.Forward(Eigen::Map<const nn::Matrix>(obs, config_.obs_dim, 1), act_ws_);
  for (int i = 0; i < config_.act_dim; ++i) action[i] = out(i, 0);
}

UpdateMetrics DdpgfdLearner::Update(const core::TransitionBatch& batch, std::vector<double>* priorities,
                                    bool update_actor) {
  const int B = batch.size();
  const int obs = config_.obs_dim, act = config_.act_dim;
  const float gamma = config_.gamma;
  UpdateMetrics m;

  // Targets. 1-step: R_1 = r + gamma Q'(s', pi'(s')), no bootstrap past a terminal s'.
  target_in_.resize(obs + act, B);
  target_in_.topRows(obs) = batch.s_next;
  target_in_.bottomRows(act) = target_actor_.Forward(batch.s_next, target_actor_ws_);
  target_q1_ = target_critic_.Forward(target_in_, target_critic_ws_).row(0).transpose();
  target_q1_ = batch.r + gamma * (1.0f - batch.done.array()).matrix().cwiseProduct(target_q1_);
  // n-step: R_n = sum_i gamma^i r_i + gamma^n Q'(s_n, pi'(s_n)), no bootstrap past a terminal.
  if (config_.use_n_step) {
    target_in_.topRows(obs) = batch.s_n;
    target_in_.bottomRows(act) = target_actor_.Forward(batch.s_n, target_actor_ws_);
    target_qn_ = target_critic_.Forward(target_in_, target_critic_ws_).row(0).transpose();
    target_qn_ = batch.n_step_return +
                 batch.gamma_n.cwiseProduct((1.0f - batch.n_step_done.array()).matrix()).cwiseProduct(target_qn_);
  }

  // Critic: L = mean_i w_i [ delta1^2 + lambda1 * 0.5 deltan^2 ] + lambda2 * L2reg(Q)
  // (L1 and Ln exactly as the paper writes them).
  critic_in_.resize(obs + act, B);
  critic_in_.topRows(obs) = batch.s;
  critic_in_.bottomRows(act) = batch.a;
  const nn::Matrix& q = critic_.Forward(critic_in_, critic_ws_);
  q_stored_ = q.row(0).transpose();  // Q(s, a) at the stored actions: the Q filter's reference
  td1_ = target_q1_ - q_stored_;     // delta_1 = R_1 - Q(s, a)
  dq_.resize(1, B);
  const float inv_b = 1.0f / static_cast<float>(B);
  double l1 = 0.0, ln = 0.0;
  for (int i = 0; i < B; ++i) {
    const float w = batch.weight[i];
    l1 += w * td1_[i] * td1_[i];
    float g = -2.0f * w * td1_[i];  // dL1/dQ
    if (config_.use_n_step) {
      const float dn = target_qn_[i] - q(0, i);
      ln += 0.5 * w * dn * dn;
      g += -config_.lambda1 * w * dn;  // d(lambda1 Ln)/dQ
    }
    dq_(0, i) = g * inv_b;
  }
  m.l1 = l1 * inv_b;
  m.ln = ln * inv_b;
  m.mean_q = q.mean();
  m.mean_abs_td = td1_.cwiseAbs().mean();
  m.demo_fraction = batch.is_demo.mean();
  m.critic_loss = m.l1 + config_.lambda1 * m.ln + config_.lambda2 * critic_.L2Norm2Half();
  critic_.ZeroGrads();
  critic_.Backward(dq_, critic_ws_, /*accumulate_params=*/true, /*input_grad=*/false);
  critic_.AddL2Grad(config_.lambda2);
  // For the priorities: grad_a Q(s_i, a_i) at the stored action, as the paper
  // writes it -- one more backward pass of the critic at the same forward
  // (output gradient 1 per item), before anything steps.
  if (priorities != nullptr) {
    dq_.setOnes();
    critic_.Backward(dq_, critic_ws_, /*accumulate_params=*/false);
    grad_a_ = critic_ws_.input_grad.bottomRows(act);
  }

  // Actor: L = -mean_i Q(s_i, pi(s_i)) + lambda2 L2reg(pi); the gradient flows
  // through the critic's input (its parameters are not touched). Both losses
  // use the parameters of this update's start; both networks then step.
  // Unweighted by the importance weights (a choice; the paper says only
  // "updates to the network are weighted"): the weights undo the sampling
  // bias of the critic's regression targets; the actor climbs Q on whatever
  // states the batch holds, and weighting it would mostly shrink its step on
  // the demonstrations, which ε_D makes the most sampled. Not measured.
  critic_in_.bottomRows(act) = actor_.Forward(batch.s, actor_ws_);
  const nn::Matrix& q_pi = critic_.Forward(critic_in_, critic_ws_);
  m.actor_loss = -q_pi.mean() + config_.lambda2 * actor_.L2Norm2Half();
  dq_.setConstant(-inv_b);
  critic_.Backward(dq_, critic_ws_, /*accumulate_params=*/false);
  dpi_ = critic_ws_.input_grad.bottomRows(act);  // dL/da = -grad_a Q / B
  if (config_.bc_weight > 0.0f) AddBehaviourCloning(batch, q_pi, m);
  actor_.ZeroGrads();
  actor_.Backward(dpi_, actor_ws_, /*accumulate_params=*/true, /*input_grad=*/false);
  actor_.AddL2Grad(config_.lambda2);
  critic_adam_.Step(critic_.params(), critic_.grads());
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
    target_critic_.SoftUpdateFrom(critic_, config_.tau);
  } else if (updates_ % config_.target_period == 0) {
    target_actor_.CopyFrom(actor_);
    target_critic_.CopyFrom(critic_);
  }
  return m;
}

// Not the paper's (DdpgfdConfig::bc_weight): L_BC = (1/B) sum_{i demo, kept}
// |pi(s_i) - a_i|^2, kept where Q(s_i, a_i) > Q(s_i, pi(s_i)) under the Q
// filter; its gradient 2 bc_weight (pi(s_i) - a_i) / B joins dL/da.
void DdpgfdLearner::AddBehaviourCloning(const core::TransitionBatch& batch, const nn::Matrix& q_pi, UpdateMetrics& m) {
  const int B = batch.size();
  const nn::Matrix& pi = actor_ws_.post.back();  // this update's pi(s), from the forward above
  const float scale = 2.0f * config_.bc_weight / static_cast<float>(B);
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
  m.actor_loss += config_.bc_weight * m.bc_loss;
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
