#include "tools/train/train_config.h"

#include <algorithm>
#include <filesystem>

#include "common/error.h"
#include "learner/ddpgfd_config.h"

namespace ddpgfd::train {

const std::vector<std::pair<std::string_view, Algo>>& AlgoNames() {
  static const std::vector<std::pair<std::string_view, Algo>> names{{"ddpgfd", Algo::kDdpgfd}, {"bc", Algo::kBc}};
  return names;
}

void TrainConfig::Validate() const {
  if (seed < 0) throw StartupError("--seed: must be >= 0");
  if (demos.empty()) throw StartupError("--demos: a number or a demonstration log");
  if (const int n = DemoCount(); n > 100000) throw StartupError("--demos: at most 100000 scripted demonstrations");
  if (DemoCount() < 0 && !std::filesystem::exists(demos)) throw StartupError("--demos: no such file '" + demos + "'");
  if (algo == Algo::kBc && !HasDemos()) throw StartupError("--algo bc needs demonstrations (--demos)");
  if (threads < 1 || threads > 256) throw StartupError("--threads: must be in [1, 256]");
  if (env_steps < 1) throw StartupError("--env-steps: must be >= 1");
  if (updates_per_step < 0 || updates_per_step > 1000) throw StartupError("--updates-per-step: must be in [0, 1000]");
  if (batch < 1 || batch > 65536) throw StartupError("--batch: must be in [1, 65536]");
  nn::CheckLayerWidths(hidden, "--hidden");
  if (n_step < 1 || n_step > 1000) throw StartupError("--n-step: must be in [1, 1000]");
  if (!(noise >= 0.0 && noise <= 10.0)) throw StartupError("--noise: must be in [0, 10]");
  if (!(noise_correlation >= 0.0 && noise_correlation < 1.0)) throw StartupError("--noise-correlation: must be in [0, 1)");
  if (!(takeover >= 0.0 && takeover <= 1.0)) throw StartupError("--takeover: must be in [0, 1]");
  if (takeover > 0.0 && algo == Algo::kBc) throw StartupError("--takeover: --algo bc never acts, so nothing can be taken over");
  if (pretrain_updates < 0) throw StartupError("--pretrain-updates: must be >= 0");
  if (!(beta >= 0.0 && beta <= 1.0)) throw StartupError("--beta: must be in [0, 1]");
  if (!(replay.demo_fraction >= 0.0 && replay.demo_fraction < 1.0)) {
    throw StartupError("--replay.demo_fraction: must be in [0, 1)");
  }
  if (replay.demo_fraction > 0.0 && !HasDemos()) throw StartupError("--replay.demo_fraction needs demonstrations (--demos)");
  if (eval_every < 1) throw StartupError("--eval-every: must be >= 1");
  if (eval_episodes < 1) throw StartupError("--eval-episodes: must be >= 1");
  if (final_eval_episodes < 1) throw StartupError("--final-eval-episodes: must be >= 1");
  learner::DdpgfdConfig with_reward = learner;  // the trainers hand the learner this run's reward
  with_reward.reward = reward;
  with_reward.ValidateHyperparameters();
}

int TrainConfig::DemoCount() const {
  if (demos.empty() || demos.size() > 9 || !std::all_of(demos.begin(), demos.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
    return -1;
  }
  return std::stoi(demos);
}

void RegisterTrainConfig(ConfigRegistry& r, TrainConfig& c) {
  r.Add("task", &c.task, "task to train: slot, peg, drive, clip, cable");
  r.AddEnum("reward", &c.reward, core::RewardKindNames(), "the reward that trains");
  r.AddEnum("algo", &c.algo, AlgoNames(), "ddpgfd (DDPG without demonstrations) or behaviour cloning");
  r.Add("demos", &c.demos, "N scripted demonstrations, or a demonstration log (ddpgfd demos)");
  r.Add("seed", &c.seed, "random seed");
  r.Add("threads", &c.threads,
        "threads for the network products (Eigen/OpenMP): up to this many, the fastest count, measured again every 10-80 s; "
        "1: one, reproducibly");
  r.Add("out", &c.out, "output directory: curve.csv, summary.json, policy.nn, curve.png");
  r.Add("env-steps", &c.env_steps, "environment steps to train for");
  r.Add("updates-per-step", &c.updates_per_step, "learning updates per environment step");
  r.Add("batch", &c.batch, "minibatch size");
  r.Add("hidden", &c.hidden, "hidden layer widths of actor and critic (e.g. --hidden 256 256)");
  r.Add("n-step", &c.n_step, "n of the n-step return");
  r.Add("noise", &c.noise, "std of the Gaussian action noise");
  r.Add("noise-correlation", &c.noise_correlation,
        "not the paper's: the noise's step-to-step correlation rho, an AR(1) process with the same N(0, noise^2) each "
        "step (0: white noise, the paper's)");
  r.Add("takeover", &c.takeover,
        "not the paper's (interventions, in simulation): the share of training episodes the scripted demonstrator "
        "takes over at a random step and finishes; its successful finishes enter the replay as demonstrations (0: none)");
  r.Add("pretrain-updates", &c.pretrain_updates, "demonstration-only updates before acting");
  r.Add("pretrain-critic-only", &c.pretrain_critic_only, "pre-training steps the critic only");
  r.Add("beta", &c.beta, "importance-sampling exponent");
  r.Add("eval-every", &c.eval_every, "env steps between evaluations (curve points)");
  r.Add("eval-episodes", &c.eval_episodes, "episodes per curve point");
  r.Add("final-eval-episodes", &c.final_eval_episodes, "episodes of the final evaluation");
  learner::RegisterDdpgfdConfig(r, c.learner);
  r.Add("replay.capacity", &c.replay.capacity, "agent transitions kept (FIFO)");
  r.Add("replay.alpha", &c.replay.alpha, "priority exponent");
  r.Add("replay.demo_fraction", &c.replay.demo_fraction,
        "not the paper's (RLPD): share of every minibatch drawn from the demonstrations, importance-weighted per "
        "region (0: one prioritized draw over both, the paper's)");
}

}  // namespace ddpgfd::train
