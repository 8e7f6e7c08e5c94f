#include "tools/train/in_process_trainer.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "actor/nstep.h"
#include "common/error.h"
#include "common/time.h"
#include "nn/compute_runtime.h"
#include "learner/observation_normalizer.h"
#include "nn/param_file.h"
#include "sim/environment.h"
#include "sim/observation_samples.h"
#include "tools/demos/demo_log.h"
#include "tools/demos/demo_recorder.h"

namespace ddpgfd::train {

namespace {

float TrainingReward(const TrainConfig& c, const sim::StepResult& r) {
  return c.reward == "sparse" ? r.sparse_reward : r.shaped_reward;
}

// Episodes of the deterministic policy (no noise), seeds disjoint from training.
CurvePoint Evaluate(const TrainConfig& c, learner::DdpgfdLearner& learner, const learner::ObservationNormalizer& norm,
                    sim::Environment& env, int episodes, uint64_t seed_base, double* success_steps = nullptr) {
  CurvePoint p;
  std::vector<float> action(static_cast<size_t>(env.act_dim()));
  int64_t steps_of_successes = 0;
  int successes = 0;
  for (int e = 0; e < episodes; ++e) {
    auto obs = env.Reset(seed_base + static_cast<uint64_t>(e));
    double ret = 0.0;
    for (int t = 0; t < env.max_steps(); ++t) {
      norm.Apply(obs);
      learner.Act(obs.data(), action.data());
      const auto r = env.Step(action);
      ret += TrainingReward(c, r);
      obs = r.obs;
      if (r.terminated || r.truncated) {
        p.mean_shaped += r.shaped_reward;
        if (r.success) {
          ++successes;
          steps_of_successes += t + 1;
        }
        break;
      }
    }
    p.mean_return += ret;
  }
  p.success_rate = static_cast<double>(successes) / episodes;
  p.mean_return /= episodes;
  p.mean_shaped /= episodes;
  if (success_steps != nullptr) *success_steps = successes ? static_cast<double>(steps_of_successes) / successes : 0.0;
  return p;
}

learner::ObservationNormalizer MakeNormalizer(sim::Environment& env) {
  return learner::ObservationNormalizer::FromSamples(sim::RandomActionObservations(env));
}

void WriteOutputs(const TrainConfig& c, const TrainResult& result, const learner::DdpgfdLearner& learner,
                  const learner::ObservationNormalizer& norm) {
  namespace fs = std::filesystem;
  fs::create_directories(c.out);
  {
    std::ofstream csv(c.out + "/curve.csv");
    csv << "env_step,success_rate,mean_return,mean_shaped\n";
    for (const auto& p : result.curve) {
      csv << p.env_step << ',' << p.success_rate << ',' << p.mean_return << ',' << p.mean_shaped << '\n';
    }
  }
  const nn::Mlp normalizer = norm.AsNetwork();
  nn::SaveNetworks(c.out + "/policy.nn", {{"normalizer", &normalizer, nullptr},
                                          {"actor", &learner.actor(), nullptr},
                                          {"critic", &learner.critic(), nullptr}});
  const nlohmann::json summary = {
      {"final_eval_success", result.final_eval.success_rate},
      {"final_eval_mean_return", result.final_eval.mean_return},
      {"final_eval_mean_shaped", result.final_eval.mean_shaped},
      {"final_eval_episodes", c.final_eval_episodes},
      {"steps_per_success", result.success_mean_steps},
      {"demos", result.demos},
      {"demo_success", result.demo_success},
      {"demo_mean_steps", result.demo_mean_steps},
      {"env_steps", result.env_steps},
      {"updates", result.updates},
      {"wall_s", result.wall_s},
      {"config",
       {{"task", c.task}, {"reward", c.reward}, {"algo", c.algo}, {"demos", c.demos}, {"seed", c.seed},
        {"env_steps", c.env_steps}, {"updates_per_step", c.updates_per_step}, {"batch", c.batch},
        {"n_step", c.n_step}, {"noise", c.noise}, {"pretrain_updates", c.pretrain_updates}, {"beta", c.beta},
        {"actor_hidden", c.learner.actor_hidden}, {"critic_hidden", c.learner.critic_hidden},
        {"actor_lr", c.learner.actor_lr}, {"critic_lr", c.learner.critic_lr}, {"gamma", c.learner.gamma},
        {"lambda1", c.learner.lambda1}, {"lambda2", c.learner.lambda2}, {"lambda3", c.learner.lambda3},
        {"eps", c.learner.eps}, {"eps_demo", c.learner.eps_demo}, {"target_period", c.learner.target_period},
        {"tau", c.learner.tau}, {"alpha", c.replay.alpha}, {"replay_capacity", c.replay.capacity}}}};
  std::ofstream(c.out + "/summary.json") << summary.dump(2) << '\n';
  // The PNG through gnuplot (scripts/setup installs gnuplot-nox).
  const std::string script = c.out + "/curve.gp";
  std::ofstream(script) << "set terminal pngcairo size 900,500\nset output '" << c.out << "/curve.png'\n"
                        << "set datafile separator ','\nset key bottom right noenhanced\n"
                        << "set xlabel 'environment steps'\nset ylabel 'success rate / shaped reward'\n"
                        << "set yrange [0:1.05]\nset grid\nset title noenhanced\nset title '" << c.algo << (c.HasDemos() ? "" : " (no demos)")
                        << " on " << c.task << ", " << c.reward << " reward, seed " << c.seed << "'\n"
                        << "plot '" << c.out << "/curve.csv' skip 1 using 1:2 with linespoints lw 2 title 'success rate', "
                        << "'' skip 1 using 1:4 with lines title 'shaped reward at episode end'\n";
  if (std::system(("gnuplot '" + script + "' 2>/dev/null").c_str()) != 0) {
    std::fprintf(stderr, "warning: gnuplot failed; no curve.png (scripts/setup installs gnuplot-nox)\n");
  }
}

}  // namespace

TrainResult Train(const TrainConfig& config, const std::function<void(const std::string&)>& progress) {
  config.Validate();
  nn::SetComputeThreads(config.threads);
  const auto start = std::chrono::steady_clock::now();
  auto env = sim::MakeEnvironment(config.task);
  TrainConfig c = config;
  c.learner.obs_dim = env->obs_dim();
  c.learner.act_dim = env->act_dim();
  c.learner.seed = static_cast<uint64_t>(config.seed);
  c.learner.actor_hidden.clear();
  for (const auto& h : c.hidden) c.learner.actor_hidden.push_back(std::stoi(h));
  c.learner.critic_hidden = c.learner.actor_hidden;
  c.replay.obs_dim = env->obs_dim();
  c.replay.act_dim = env->act_dim();
  // Demonstrations: recorded now by the scripted demonstrator, or read from a log.
  demos::DemoSet demo_set;
  if (c.HasDemos()) {
    demo_set = c.DemoCount() > 0 ? demos::RecordDemos(c.task, c.DemoCount(), static_cast<uint64_t>(c.seed))
                                 : demos::ReadDemoLog(c.demos, c.task);
  }
  int64_t demo_steps = 0;
  for (const auto& e : demo_set.episodes) demo_steps += static_cast<int64_t>(e.steps.size());
  c.replay.demo_capacity = std::max<int64_t>(1, demo_steps);
  const learner::ObservationNormalizer norm = MakeNormalizer(*env);
  // Evaluations run in their own environment: the training episode in
  // progress must continue from where it was.
  auto eval_env = sim::MakeEnvironment(config.task);
  learner::DdpgfdLearner learner(c.learner);
  replay::PrioritizedReplay replay(c.replay);
  std::mt19937_64 rng(static_cast<uint64_t>(config.seed) * 7919 + 13);
  TrainResult result;

  // Demonstrations, kept forever; their n-step fields are rebuilt with this
  // run's n and gamma, and their reward is the one this run trains on.
  if (!demo_set.episodes.empty()) {
    for (actor::Episode episode : demo_set.episodes) {
      for (auto& step : episode.steps) {
        norm.Apply(step.s);
        if (c.reward == "shaped") step.r = step.shaped;
      }
      norm.Apply(episode.final_obs);
      for (const auto& t : actor::BuildTransitions(episode, c.n_step, c.learner.gamma, true, -1)) {
        if (!replay.AddDemo(t)) throw StartupError("--demos: more demonstration steps than the demonstration region holds");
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
    if (c.algo == "bc") {
      last.actor_loss = learner.BehaviourCloningStep(sample.batch);
      return;
    }
    last = learner.Update(sample.batch, &priorities, update_actor);
    for (size_t i = 0; i < sample.keys.size(); ++i) replay.UpdatePriority(sample.keys[i], priorities[i]);
  };
  for (int k = 0; k < c.pretrain_updates && c.HasDemos(); ++k) learn(true, !c.pretrain_critic_only);

  const uint64_t eval_seed = 1'000'000'000ull + static_cast<uint64_t>(config.seed) * 100'000;
  auto record = [&](int64_t step) {
    CurvePoint p = Evaluate(c, learner, norm, *eval_env, c.eval_episodes, eval_seed);
    p.env_step = step;
    result.curve.push_back(p);
    if (progress) {
      char line[200];
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::snprintf(line, sizeof(line),
                    "step %6ld/%ld  updates %7ld  success %5.1f%%  return %6.2f  shaped %.3f  Q %.2f  |td| %.3f  "
                    "demos %.2f  %.0fs",
                    static_cast<long>(step), static_cast<long>(c.env_steps), static_cast<long>(learner.updates()),
                    100.0 * p.success_rate, p.mean_return, p.mean_shaped, last.mean_q, last.mean_abs_td,
                    last.demo_fraction, elapsed);
      progress(line);
    }
  };
  record(0);

  std::normal_distribution<float> noise(0.0f, static_cast<float>(c.noise));
  std::vector<float> action(static_cast<size_t>(env->act_dim()));
  uint64_t episode_seed = static_cast<uint64_t>(config.seed) * 1'000'003ull;
  actor::Episode episode;
  auto obs = norm.Applied(env->Reset(episode_seed++));
  for (int64_t step = 1; step <= c.env_steps; ++step) {
    if (c.algo == "bc") {
      for (int u = 0; u < c.updates_per_step; ++u) learn(true);  // BC never acts while learning
    } else {
      learner.Act(obs.data(), action.data());
      for (auto& a : action) a = std::clamp(a + noise(rng), -1.0f, 1.0f);
      const auto r = env->Step(action);
      episode.steps.push_back({obs, action, TrainingReward(c, r), r.shaped_reward});
      obs = norm.Applied(r.obs);
      if (r.terminated || r.truncated) {
        episode.terminated = r.terminated;
        episode.final_obs = obs;
        for (const auto& t : actor::BuildTransitions(episode, c.n_step, c.learner.gamma, false, learner.updates())) {
          replay.Add(t);
        }
        episode = {};
        obs = norm.Applied(env->Reset(episode_seed++));
      }
      if (replay.size() >= c.batch) {
        for (int u = 0; u < c.updates_per_step; ++u) learn(false);
      }
    }
    if (step % c.eval_every == 0) record(step);
  }

  result.final_eval = Evaluate(c, learner, norm, *eval_env, c.final_eval_episodes, eval_seed + 50'000, &result.success_mean_steps);
  result.final_eval.env_step = c.env_steps;
  result.env_steps = c.algo == "bc" ? 0 : c.env_steps;
  result.updates = learner.updates();
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!c.out.empty()) WriteOutputs(c, result, learner, norm);
  return result;
}

}  // namespace ddpgfd::train
