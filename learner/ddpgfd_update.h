#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nn/adam.h"
#include "nn/mlp.h"
#include "core/reward_kind.h"
#include "core/transition.h"

namespace ddpgfd::learner {

// Hyperparameters of the DDPGfD update (paper: ../shared/seed/). The paper fixes
// none of these except the structure; defaults are what the built-in task was
// measured to learn with (docs/RESULTS.md).
struct DdpgfdConfig {
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<int> actor_hidden{64, 64};
  std::vector<int> critic_hidden{64, 64};
  bool critic_layer_norm = false;  // layer norm before each hidden ReLU of the critic (RLPD, SERL)
  float actor_lr = 1e-3f;
  float critic_lr = 1e-3f;
  float gamma = 0.97f;
  float lambda1 = 1.0f;    // weight of the n-step loss L_n
  float lambda2 = 1e-5f;   // L2 regularisation of both networks
  float lambda3 = 1.0f;    // weight of |grad_a Q|^2 in the priority
  float eps = 1e-3f;       // priority floor of every transition
  float eps_demo = 0.1f;   // extra priority of demonstrations
  int target_period = 100; // N': replace target networks every N' updates (hard)
  float tau = 0.0f;        // > 0: soft updates theta' <- tau theta + (1 - tau) theta' every update instead
  bool use_n_step = true;  // false: L1 only (ablation)
  // Not the paper's: a behaviour-cloning term on the demonstrations in the
  // actor's loss, bc_weight * (1/B) sum_demos |pi(s_i) - a_i|^2, with the Q
  // filter of Nair et al. 2018 ("Overcoming exploration in RL with
  // demonstrations") when q_filter: only where the critic rates the
  // demonstrated action above the actor's, Q(s_i, a_i) > Q(s_i, pi(s_i)).
  // 0 (off) is DDPGfD as the paper has it; docs/RESULTS.md measures it.
  float bc_weight = 0.0f;
  bool q_filter = true;
  // > 0: the weight halves every bc_halflife updates (bc_weight 2^(-updates /
  // bc_halflife)), imitation first and the critic's gradient taking over, as
  // DAPG (Rajeswaran et al. 2018) decays its demonstration term. 0: constant.
  double bc_halflife = 0.0;
  // Not the paper's: 2 critics (clipped double Q, Fujimoto et al. 2018, TD3),
  // each initialised on its own and trained on the same targets, the targets
  // bootstrapping from the smaller of the two target critics'
  // Q'(s', pi'(s')); the actor climbs their mean. 1 (the paper's) or 2.
  // Against the over-estimate the max over actions feeds back into the
  // bootstrap; docs/RESULTS.md measures it.
  int critics = 1;
  // Not the paper's: clip both critic targets, R_1 and R_n, to the returns
  // the reward allows (core::PossibleReturns: [0, 10] sparse, [0, 1/(1-gamma)]
  // shaped), as HER's implementation clips its targets to [-1/(1-gamma), 0]
  // (Andrychowicz et al. 2017). The bootstrap Q'(s', pi'(s')) is the max over
  // actions of an estimate, so it errs upwards, and an over-estimate fed back
  // grows without the reward ever paying it (a clip run's Q reached 23.5 with
  // no return above 10, and never learned). Measured on clip, it is no fix:
  // 2 of 8 seeds >= 95% against 6 of 8 without (docs/RESULTS.md).
  bool target_clip = false;
  // Not the paper's: periodic resets (Nikishin et al. 2022, "The primacy bias
  // in deep RL"; D'Oro et al. 2023 at high replay ratios): after every
  // reset_every updates, up to `resets` times, the actor and the critics are
  // initialised afresh (each reset from its own seed), their optimisers
  // restart and the targets copy them; the replay and its priorities are
  // kept. At 40 updates per env step a run fits its networks to its first
  // data many times over; a run that has settled on a poor policy early
  // (clip's runs that never learn) then relearns from everything gathered
  // since. 0 (off) is the paper's. docs/RESULTS.md measures it.
  int64_t reset_every = 0;
  int32_t resets = 0;
  // In [0, 1): at a reset each network becomes reset_keep theta + (1 -
  // reset_keep) theta_fresh, the "shrink and perturb" of Ash & Adams 2020 (BBF,
  // Schwarzer et al. 2023, uses 0.5), which keeps part of what was learned.
  // 0: a full reset.
  float reset_keep = 0.0f;
  // The reward the transitions carry; only target_clip reads it.
  core::RewardKind reward = core::RewardKind::kSparse;
  // The network kernels' x86-64 level (nn/isa_kernels.h): a level's name
  // (tests compare levels), or "auto": the process's choice, which is the
  // widest this CPU runs unless something selected another. Process-wide: the
  // learner's constructor selects a named one.
  std::string kernels = "auto";
  uint64_t seed = 1;

  void Validate() const;  // throws StartupError naming the field
  // Everything but the sizes, which a trainer learns from the task only
  // after it has started: a trainer checks these before it records or
  // starts anything.
  void ValidateHyperparameters() const;
};

// Named metrics of one update.
struct UpdateMetrics {
  double critic_loss = 0;   // L1 + lambda1 Ln + lambda2 L2reg (IS-weighted batch means)
  double l1 = 0, ln = 0;
  double actor_loss = 0;    // -mean Q(s, pi(s)) + bc_weight bc_loss + lambda2 L2reg (this update's bc_weight)
  double bc_loss = 0;       // (1/B) sum over the demonstrations the filter kept of |pi(s) - a|^2
  double bc_kept = 0;       // share of the batch's demonstrations the Q filter kept (1 without it)
  double bc_weight = 0;     // the weight this update used (bc_weight, decayed by bc_halflife)
  double mean_q = 0;        // mean Q(s, a)
  double mean_abs_td = 0;   // mean |delta_1|
  double mean_grad_a = 0;   // mean |grad_a Q(s, a)| at the stored actions (only when priorities are asked for)
  double demo_fraction = 0; // share of demonstrations in the batch
};

// The actor and critic, their target networks and optimisers, and the DDPGfD
// update. The critic sees [s; a] at its input; the actor ends in tanh (actions
// in [-1, 1]).
class DdpgfdLearner {
 public:
  explicit DdpgfdLearner(const DdpgfdConfig& config);

  // One update on a minibatch (weights in batch.weight). Writes one new priority
  // per item: delta_1^2 + lambda3 |grad_a Q(s_i, a_i)|^2 + eps (+ eps_demo),
  // the action gradient at the stored action a_i (the paper's formula; it
  // costs one more backward pass of the critic, only when priorities are asked
  // for). update_actor = false steps the critic only (critic pre-training on
  // demonstrations).
  UpdateMetrics Update(const core::TransitionBatch& batch, std::vector<double>* priorities, bool update_actor = true);

  // Supervised imitation step (the behaviour-cloning baseline): L2 between
  // pi(s) and the batch actions, + lambda2 L2reg. Returns the loss.
  double BehaviourCloningStep(const core::TransitionBatch& batch);

  // Targets := online networks (after loading or editing parameters).
  void SyncTargets();

  // pi(s) for one observation.
  void Act(const float* obs, float* action);

  // Critic k of config().critics (k = 0: the one the priorities, mean_q and
  // the Q filter use).
  const nn::Mlp& actor() const { return actor_; }
  const nn::Mlp& critic(int k = 0) const { return critics_[static_cast<size_t>(k)].net; }
  nn::Mlp& mutable_actor() { return actor_; }
  nn::Mlp& mutable_critic(int k = 0) { return critics_[static_cast<size_t>(k)].net; }
  const nn::Mlp& target_actor() const { return target_actor_; }
  const nn::Mlp& target_critic(int k = 0) const { return critics_[static_cast<size_t>(k)].target; }
  const nn::Adam& actor_optimizer() const { return actor_adam_; }
  const nn::Adam& critic_optimizer(int k = 0) const { return critics_[static_cast<size_t>(k)].adam; }
  int critic_count() const { return static_cast<int>(critics_.size()); }
  int64_t updates() const { return updates_; }
  // How many resets (reset_every) have happened by this update count.
  int resets_done() const;
  // Restoring a checkpoint.
  nn::Mlp& mutable_target_actor() { return target_actor_; }
  nn::Mlp& mutable_target_critic(int k = 0) { return critics_[static_cast<size_t>(k)].target; }
  nn::Adam& mutable_actor_optimizer() { return actor_adam_; }
  nn::Adam& mutable_critic_optimizer(int k = 0) { return critics_[static_cast<size_t>(k)].adam; }
  void set_updates(int64_t updates) { updates_ = updates; }
  const DdpgfdConfig& config() const { return config_; }

  // Network specs this config builds.
  static nn::MlpSpec ActorSpec(const DdpgfdConfig& c);
  static nn::MlpSpec CriticSpec(const DdpgfdConfig& c);

 private:
  // One critic, its target network, its optimiser and their workspaces.
  struct Critic {
    Critic(const nn::MlpSpec& spec, uint64_t seed, float lr);
    nn::Mlp net, target;
    nn::Adam adam;
    nn::MlpWorkspace ws, target_ws;
  };
  // The bootstrap value at s_next: min over the target critics of Q'(s_next, a_next).
  void TargetValue(const nn::Matrix& s_next, nn::Vector& into);
  // Critic k's loss on this update's targets: gradients into its grads (L2
  // included); k = 0 also keeps delta_1 and Q(s, a) and fills the metrics.
  void CriticLoss(int k, const core::TransitionBatch& batch, UpdateMetrics& m);
  void AddBehaviourCloning(const core::TransitionBatch& batch, const nn::Matrix& q_pi, UpdateMetrics& m);
  // Reset number k (1, 2, ...): networks := reset_keep theta + (1 -
  // reset_keep) fresh ones from seeds of their own; fresh optimisers; targets
  // := networks.
  void ResetNetworks(int k);

  DdpgfdConfig config_;
  nn::Mlp actor_, target_actor_;
  std::vector<Critic> critics_;
  nn::Adam actor_adam_;
  int64_t updates_ = 0;
  // Workspaces: reused every update, so steady-state updates allocate nothing.
  nn::MlpWorkspace actor_ws_, target_actor_ws_, act_ws_;
  nn::Matrix critic_in_, target_in_, dq_, dpi_, grad_a_;
  nn::Vector target_q1_, target_qn_, target_k_, td1_, q_stored_;
  core::ReturnBounds target_bounds_;  // with target_clip: what the targets are clipped to
};

}  // namespace ddpgfd::learner
