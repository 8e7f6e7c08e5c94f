#include "tools/train/train_outputs.h"

#include "common/seed.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace ddpgfd::train {

uint64_t EvaluationSeed(int64_t run_seed) { return DeriveSeed(static_cast<uint64_t>(run_seed), "evaluation"); }
uint64_t FinalEvaluationSeed(int64_t run_seed) {
  return DeriveSeed(static_cast<uint64_t>(run_seed), "final-evaluation");
}

float TrainingReward(const TrainConfig& c, const sim::StepResult& r) {
  return core::TrainingReward(c.reward, r.sparse_reward, r.shaped_reward);
}

CurvePoint Evaluate(const TrainConfig& c, const ActFn& act, sim::Environment& env, int episodes, uint64_t seed_base,
                    double* success_steps, const EvaluationHooks& hooks) {
  CurvePoint p;
  std::vector<float> action(static_cast<size_t>(env.act_dim()));
  int64_t steps_of_successes = 0;
  int successes = 0;
  for (int e = 0; e < episodes; ++e) {
    auto obs = env.Reset(seed_base + static_cast<uint64_t>(e));
    double ret = 0.0;
    for (int t = 0; t < env.max_steps(); ++t) {
      act(obs, action);
      const auto r = env.Step(action);
      ret += TrainingReward(c, r);
      obs = r.obs;
      if (hooks.on_step) hooks.on_step({e, t, action, r}, env);
      if (sim::EndOfEpisode(r, c.reward, /*stop_at_goal=*/true).over) {  // success is what is measured
        p.mean_shaped += r.shaped_reward;
        if (r.success) {
          ++successes;
          steps_of_successes += t + 1;
        }
        if (hooks.on_end) hooks.on_end({e, seed_base + static_cast<uint64_t>(e), t + 1, r.success, r.shaped_reward}, env);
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

void WriteRunOutputs(const TrainConfig& c, const TrainResult& result, const nlohmann::json& extra) {
  namespace fs = std::filesystem;
  fs::create_directories(c.out);
  {
    std::ofstream csv(c.out + "/curve.csv");
    csv << "env_step,success_rate,mean_return,mean_shaped,wall_s\n";
    for (const auto& p : result.curve) {
      csv << p.env_step << ',' << p.success_rate << ',' << p.mean_return << ',' << p.mean_shaped << ',' << p.wall_s << '\n';
    }
  }
  // The first curve point at >= 90% success (the goals' level): when, in env
  // steps and in wall time; null when none got there.
  nlohmann::json steps_to_90 = nullptr, wall_s_to_90 = nullptr;
  for (const auto& p : result.curve) {
    if (p.success_rate >= 0.9) {
      steps_to_90 = p.env_step;
      wall_s_to_90 = p.wall_s;
      break;
    }
  }
  nlohmann::json summary = {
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
      // All learner updates (demonstration pre-training included) per env step.
      {"updates_per_env_step", result.env_steps > 0 ? static_cast<double>(result.updates) / static_cast<double>(result.env_steps) : 0.0},
      {"wall_s", result.wall_s},
      {"env_steps_to_90", steps_to_90},
      // --takeover: episodes the demonstrator took over, those it finished at
      // the goal, its env steps, and those stored as demonstrations.
      {"takeovers", {{"episodes", result.takeovers.takeovers}, {"successes", result.takeovers.successes},
                     {"steps", result.takeovers.steps}, {"demo_steps", result.takeovers.demo_steps}}},
      {"wall_s_to_90", wall_s_to_90},
      {"config",
       {{"task", c.task}, {"reward", std::string(core::Name(c.reward))}, {"algo", std::string(Name(c.algo))}, {"demos", c.demos}, {"seed", c.seed},
        {"env_steps", c.env_steps}, {"updates_per_step", c.updates_per_step}, {"batch", c.batch},
        {"n_step", c.n_step}, {"noise", c.noise}, {"noise_correlation", c.noise_correlation}, {"pretrain_updates", c.pretrain_updates}, {"takeover", c.takeover}, {"beta", c.beta},
        {"actor_hidden", c.learner.actor_hidden}, {"critic_hidden", c.learner.critic_hidden},
        {"actor_lr", c.learner.actor_lr}, {"critic_lr", c.learner.critic_lr}, {"gamma", c.learner.gamma},
        {"lambda1", c.learner.lambda1}, {"lambda2", c.learner.lambda2}, {"lambda3", c.learner.lambda3},
        {"eps", c.learner.eps}, {"eps_demo", c.learner.eps_demo}, {"target_period", c.learner.target_period},
        {"tau", c.learner.tau}, {"bc_weight", c.learner.bc_weight}, {"bc_halflife", c.learner.bc_halflife}, {"q_filter", c.learner.q_filter},
        {"critics", c.learner.critics}, {"target_clip", c.learner.target_clip}, {"reset_every", c.learner.reset_every}, {"resets", c.learner.resets}, {"reset_keep", c.learner.reset_keep},
        {"critic_layer_norm", c.learner.critic_layer_norm}, {"alpha", c.replay.alpha}, {"demo_fraction", c.replay.demo_fraction},
        {"replay_capacity", c.replay.capacity},
        {"task_defaults", c.task_defaults}}}};
  for (const auto& [key, value] : extra.items()) summary[key] = value;
  std::ofstream(c.out + "/summary.json") << summary.dump(2) << '\n';
  // The PNG through gnuplot (scripts/setup installs gnuplot-nox).
  const std::string script = c.out + "/curve.gp";
  std::ofstream(script) << "set terminal pngcairo size 900,500\nset output '" << c.out << "/curve.png'\n"
                        << "set datafile separator ','\nset key bottom right noenhanced\n"
                        << "set xlabel 'environment steps'\nset ylabel 'success rate / shaped reward'\n"
                        << "set yrange [0:1.05]\nset grid\nset title noenhanced\nset title '" << Name(c.algo) << (c.HasDemos() ? "" : " (no demos)")
                        << " on " << c.task << ", " << core::Name(c.reward) << " reward, seed " << c.seed << "'\n"
                        << "plot '" << c.out << "/curve.csv' skip 1 using 1:2 with linespoints lw 2 title 'success rate', "
                        << "'' skip 1 using 1:4 with lines title 'shaped reward at episode end'\n";
  // NOLINTNEXTLINE(concurrency-mt-unsafe): called once, after the run, from the main thread.
  if (std::system(("gnuplot '" + script + "' 2>/dev/null").c_str()) != 0) {
    std::fprintf(stderr, "warning: gnuplot failed; no curve.png (scripts/setup installs gnuplot-nox)\n");
  }
}

}  // namespace ddpgfd::train
