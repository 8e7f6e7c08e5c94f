#include "learner/ddpgfd_config.h"

namespace ddpgfd::learner {

void RegisterDdpgfdConfig(ConfigRegistry& r, DdpgfdConfig& c) {
  r.Add("learner.actor_lr", &c.actor_lr, "actor learning rate");
  r.Add("learner.critic_lr", &c.critic_lr, "critic learning rate");
  r.Add("learner.gamma", &c.gamma, "discount");
  r.Add("learner.lambda1", &c.lambda1, "weight of the n-step loss");
  r.Add("learner.lambda2", &c.lambda2, "L2 regularisation");
  r.Add("learner.lambda3", &c.lambda3, "weight of |grad_a Q|^2 in the priority");
  r.Add("learner.eps", &c.eps, "priority epsilon");
  r.Add("learner.eps_demo", &c.eps_demo, "extra priority of demonstrations");
  r.Add("learner.target_period", &c.target_period, "N': updates between target replacements");
  r.Add("learner.tau", &c.tau, "soft target update rate (0: hard every N')");
  r.Add("learner.bc_weight", &c.bc_weight,
        "not the paper's: weight of a behaviour-cloning loss on the demonstrations in the actor's loss (0: off)");
  r.Add("learner.bc_halflife", &c.bc_halflife,
        "with bc_weight: updates over which its weight halves (0: constant)");
  r.Add("learner.q_filter", &c.q_filter,
        "with bc_weight: clone a demonstration only where Q(s, a_demo) > Q(s, pi(s)) (Nair et al. 2018)");
  r.Add("learner.critics", &c.critics,
        "not the paper's: 2 = clipped double Q (TD3): bootstrap from the smaller of two critics' targets (1: off)");
  r.Add("learner.target_clip", &c.target_clip,
        "not the paper's: clip the critic's targets to the returns the reward allows ([0, 10] sparse, "
        "[0, 1/(1-gamma)] shaped)");
  r.Add("learner.reset_every", &c.reset_every,
        "not the paper's: re-initialise actor and critics (and their optimisers) every N updates, keeping the "
        "replay (Nikishin et al. 2022; 0: off)");
  r.Add("learner.resets", &c.resets, "with reset_every: how many resets, after N, 2N, ... updates");
  r.Add("learner.reset_keep", &c.reset_keep,
        "with reset_every: keep this share of each network at a reset, theta <- k theta + (1 - k) theta_fresh "
        "(shrink and perturb; 0: a full reset)");
  r.Add("learner.critic_layer_norm", &c.critic_layer_norm, "layer norm before each hidden ReLU of the critic");
  r.Add("learner.kernels", &c.kernels,
        "x86-64 level of the network kernels: auto (the widest this CPU runs) | x86-64 | x86-64-v2 | x86-64-v3 | x86-64-v4");
}

}  // namespace ddpgfd::learner
