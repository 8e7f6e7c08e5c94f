#include "tools/train/in_process_trainer.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "nn/isa_kernels.h"
#include "core/action_noise.h"
#include "core/nstep.h"
#include "common/error.h"
#include "common/time.h"
#include "nn/compute_runtime.h"
#include "nn/compute_thread_tuner.h"
#include "core/observation_normalizer.h"
#include "nn/param_file.h"
#include "sim/environment.h"
#include "common/seed.h"
#include "tools/train/task_normalizer.h"
#include "msgs/demo_log.h"
#include "tools/demos/demo_recorder.h"
#include "tools/train/takeover.h"
#include "tools/train/train_outputs.h"

namespace ddpgfd::train {

namespace {

void WriteOutputs(const TrainConfig& c, const TrainResult& result, const learner::DdpgfdLearner& learner,
                  const core::ObservationNormalizer& norm) {
  std::filesystem::create_directories(c.out);
  const nn::Mlp normalizer = norm.AsNetwork();
  nn::SaveNetworks(c.out + "/policy.nn", {{"normalizer", &normalizer, nullptr},
                                          {"actor", &learner.actor(), nullptr},
                                          {"critic", &learner.critic(), nullptr}});
  WriteRunOutputs(c, result, {});
}

}  // namespace

TrainResult Train(const TrainConfig& config, const std::function<void(const std::string&)>& progress) {
  config.Validate();
  nn::SetComputeThreads(1);  // the tuner raises it where more threads measure faster
  nn::ComputeThreadTuner threads(config.threads);
  const auto start = std::chrono::steady_clock::now();
  auto env = sim::MakeEnvironment(config.task);
  TrainConfig c = config;
  c.learner.obs_dim = env->obs_dim();
  c.learner.act_dim = env->act_dim();
  c.learner.seed = static_cast<uint64_t>(config.seed);
  c.learner.reward = c.reward;  // bounds learner.target_clip
  c.learner.actor_hidden.assign(c.hidden.begin(), c.hidden.end());
  c.learner.critic_hidden = c.learner.actor_hidden;
  c.replay.obs_dim = env->obs_dim();
  c.replay.act_dim = env->act_dim();
  // Demonstrations: recorded now by the scripted demonstrator, or read from a log.
  core::DemoSet demo_set;
  if (c.HasDemos()) {
    demo_set = c.DemoCount() > 0 ? demos::RecordDemos(c.task, c.DemoCount(), static_cast<uint64_t>(c.seed))
                                 : msgs::ReadDemoLog(c.demos, c.task);
  }
  // A log recorded with another observation (another build's task, another
  // task's log renamed) would train on vectors of the wrong size: say so.
  for (const auto& e : demo_set.episodes) {
    for (const auto& step : e.steps) {
      if (static_cast<int>(step.s.size()) != env->obs_dim() || static_cast<int>(step.a.size()) != env->act_dim()) {
        throw StartupError("--demos: " + c.demos + " has observations of " + std::to_string(step.s.size()) +
                           " values and actions of " + std::to_string(step.a.size()) + "; task '" + c.task +
                           "' observes " + std::to_string(env->obs_dim()) + " and acts with " +
                           std::to_string(env->act_dim()) + " (record them again: ddpgfd demos)");
      }
    }
  }
  int64_t demo_steps = 0;
  for (const auto& e : demo_set.episodes) demo_steps += static_cast<int64_t>(e.steps.size());
  // Takeovers add demonstrations while training: at most one per env step.
  c.replay.demo_capacity = std::max<int64_t>(1, demo_steps + (c.takeover > 0.0 ? c.env_steps : 0));
  const core::ObservationNormalizer norm = TaskNormalizer(config.task);
  // Evaluations run in their own environment: the training episode in
  // progress must continue from where it was.
  auto eval_env = sim::MakeEnvironment(config.task);
  learner::DdpgfdLearner learner(c.learner);
  spdlog::info("network kernels: {}", nn::DescribeKernels());
  replay::PrioritizedReplay replay(c.replay);
  const auto seed = static_cast<uint64_t>(config.seed);
  std::mt19937_64 rng(DeriveSeed(seed, "in-process-trainer"));
  TrainResult result;

  // Demonstrations, kept forever; their n-step fields are rebuilt with this
  // run's n and gamma, and their reward is the one this run trains on. The
  // replay holds raw observations, as the stack's does; minibatches are
  // normalised when sampled.
  if (!demo_set.episodes.empty()) {
    for (core::Episode episode : demo_set.episodes) {
      core::UseTrainingReward(episode, c.reward);
      for (const auto& t : core::BuildTransitions(episode, c.n_step, c.learner.gamma, true, -1)) {
        if (!replay.AddDemo(t).has_value()) throw StartupError("--demos: more demonstration steps than the demonstration region holds");
      }
    }
    result.demos = static_cast<int>(demo_set.episodes.size());
    result.demo_success = static_cast<double>(demo_set.episodes.size()) / std::max(1, demo_set.attempts);
    result.demo_mean_steps = static_cast<double>(demo_steps) / static_cast<double>(demo_set.episodes.size());
  }

  replay::ReplaySample sample;
  std::vector<double> priorities;
  learner::UpdateMetrics last;  // of the latest update, for the progress line
  auto learn = [&](bool demos_only, bool update_actor = true) {
    if (!replay.Sample(c.batch, c.beta, rng, sample, demos_only)) return;
    norm.ApplyToBatch(sample.batch);
    if (c.algo == Algo::kBc) {
      threads.Run([&] { last.actor_loss = learner.BehaviourCloningStep(sample.batch); });
      return;
    }
    const int resets_before = learner.resets_done();
    threads.Run([&] { last = learner.Update(sample.batch, &priorities, update_actor); });
    if (learner.resets_done() != resets_before) {
      spdlog::info("networks reset ({} of {}) at update {}", learner.resets_done(), c.learner.resets, learner.updates());
    }
    for (size_t i = 0; i < sample.keys.size(); ++i) replay.UpdatePriority(sample.keys[i], priorities[i]);
  };
  for (int k = 0; k < c.pretrain_updates && c.HasDemos(); ++k) learn(true, !c.pretrain_critic_only);

  Takeover takeover(c.task, c.takeover, seed);
  const uint64_t eval_seed = EvaluationSeed(config.seed);
  std::vector<float> eval_obs;
  const ActFn act = [&](const std::vector<float>& obs, std::vector<float>& action) {
    eval_obs = norm.Applied(obs);
    action.resize(static_cast<size_t>(c.learner.act_dim));
    learner.Act(eval_obs.data(), action.data());
  };
  auto record = [&](int64_t step) {
    CurvePoint p = Evaluate(c, act, *eval_env, c.eval_episodes, eval_seed);
    p.env_step = step;
    p.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.curve.push_back(p);
    if (progress) {
      char line[240];
      const double elapsed = p.wall_s;
      // The last update's metrics: Q(s, a), |delta_1|, |grad_a Q| at the stored
      // actions, -actor loss (~ Q(s, pi(s))), the behaviour-cloning loss (0 when off).
      std::snprintf(line, sizeof(line),
                    "step %6ld/%ld  updates %7ld  success %5.1f%%  return %6.2f  shaped %.3f  Q %.2f  |td| %.3f  "
                    "|dQ/da| %.2f  -L_actor %.2f  bc %.4f  demos %.2f  %.0fs",
                    static_cast<long>(step), static_cast<long>(c.env_steps), static_cast<long>(learner.updates()),
                    100.0 * p.success_rate, p.mean_return, p.mean_shaped, last.mean_q, last.mean_abs_td,
                    last.mean_grad_a, -last.actor_loss, last.bc_loss, last.demo_fraction, elapsed);
      std::string text = line;
      if (c.takeover > 0.0) {
        const Takeover::Counts& k = takeover.counts();
        text += "  takeovers " + std::to_string(k.takeovers) + " (" + std::to_string(k.successes) + " in)";
      }
      progress(text);
    }
  };
  record(0);

  core::ActionNoise noise(c.noise, c.noise_correlation);
  std::vector<float> action(static_cast<size_t>(env->act_dim()));
  uint64_t episode_seed = DeriveSeed(seed, "episodes");
  // The episode in progress: the agent's steps, or the demonstrator's once it
  // has taken over (the agent's part is stored then, cut where it stopped).
  core::Episode episode;
  int episode_step = 0;
  auto store_agent_part = [&](bool terminal, const std::vector<float>& final_obs) {
    episode.terminated = terminal;
    episode.final_obs = final_obs;
    for (const auto& t : core::BuildTransitions(episode, c.n_step, c.learner.gamma, false, learner.updates())) replay.Add(t);
  };
  auto obs = env->Reset(episode_seed++);  // raw: normalised for acting only
  takeover.StartEpisode(env->max_steps());
  std::vector<float> obs_norm;
  for (int64_t step = 1; step <= c.env_steps; ++step) {
    if (c.algo == Algo::kBc) {
      for (int u = 0; u < c.updates_per_step; ++u) learn(true);  // BC never acts while learning
    } else {
      const bool demonstrator = takeover.Acts(episode_step);
      if (demonstrator) {
        if (takeover.just_began() && !episode.steps.empty()) {
          // The agent's part ends at the takeover, not terminal: its last
          // step bootstraps from the state the demonstrator starts from.
          store_agent_part(false, obs);
          episode = {};
        }
        action = takeover.Act(obs);
      } else {
        obs_norm = norm.Applied(obs);
        learner.Act(obs_norm.data(), action.data());
        noise.Perturb(action, rng);
      }
      const auto r = env->Step(action);
      episode.steps.push_back({obs, action, TrainingReward(c, r), r.shaped_reward});
      obs = r.obs;
      ++episode_step;
      sim::EpisodeEnd end = sim::EndOfEpisode(r, c.reward);
      // The demonstrator's part ends as a recorded demonstration does, at
      // the goal (terminal under the sparse reward only), or at its own limit.
      if (demonstrator) end = {takeover.PartOver(r.success), r.success && core::EndsOnSuccess(c.reward)};
      if (end.over) {
        if (demonstrator && r.success) {
          episode.terminated = end.terminal;
          episode.final_obs = obs;
          const auto steps = core::BuildTransitions(episode, c.n_step, c.learner.gamma, true, -1);
          // The region holds env_steps more than the recorded ones (set above).
          for (const auto& t : steps) {
            if (!replay.AddDemo(t).has_value()) throw std::logic_error("takeover: the demonstration region is full");
          }
          takeover.PartStored(true, static_cast<int64_t>(steps.size()));
        } else {
          store_agent_part(end.terminal, obs);
          if (demonstrator) takeover.PartStored(false, static_cast<int64_t>(episode.steps.size()));
        }
        episode = {};
        episode_step = 0;
        noise.Reset();
        obs = env->Reset(episode_seed++);
        takeover.StartEpisode(env->max_steps());
      }
      if (replay.size() >= c.batch) {
        for (int u = 0; u < c.updates_per_step; ++u) learn(false);
      }
    }
    if (step % c.eval_every == 0) record(step);
  }

  result.final_eval = Evaluate(c, act, *eval_env, c.final_eval_episodes, FinalEvaluationSeed(config.seed), &result.success_mean_steps);
  result.final_eval.env_step = c.env_steps;
  result.env_steps = c.algo == Algo::kBc ? 0 : c.env_steps;
  result.updates = learner.updates();
  result.takeovers = takeover.counts();
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!c.out.empty()) WriteOutputs(c, result, learner, norm);
  return result;
}

}  // namespace ddpgfd::train
