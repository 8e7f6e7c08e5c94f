#include "tools/eval/policy_eval.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "core/policy.h"
#include "nn/mlp.h"
#include "nn/param_file.h"
#include "sim/environment.h"
#include "sim/insertion_env.h"
#include "tools/train/train_outputs.h"

namespace ddpgfd::eval {

void EvalOptions::Validate() const {
  if (policy.empty()) throw StartupError("--policy: a policy file is required");
  if (episodes < 1 || episodes > 100000) throw StartupError("--episodes: must be in [1, 100000]");
  if (seed < 0) throw StartupError("--seed: must be >= 0");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(policy, ec)) throw StartupError("--policy: " + policy + " is not a file");
  for (const auto& [flag, file] : {std::pair{"--episodes-csv", &episodes_csv}, std::pair{"--trace", &trace}}) {
    if (file->empty()) continue;
    const std::filesystem::path dir = std::filesystem::absolute(*file).parent_path();
    if (!std::filesystem::is_directory(dir, ec)) {
      throw StartupError(std::string(flag) + ": " + *file + ": no directory " + dir.string());
    }
  }
}

namespace {

// The critic a policy file holds beside the actor (`ddpgfd train` and the
// learner write it): Q(s, a) and dQ/da at each traced step, which tells a
// critic flat in the action (the actor has nothing to climb) from an actor
// that does not follow a sloped one.
class CriticProbe {
 public:
  // nullopt when the file holds no network "critic"; throws StartupError when
  // it holds one of another shape than [observation; action] -> Q.
  static std::optional<CriticProbe> FromFile(const std::string& path, int obs_dim, int act_dim) {
    for (nn::LoadedNetwork& n : nn::LoadNetworks(path)) {
      if (n.name != "critic") continue;
      const nn::MlpSpec& spec = n.network.spec();
      if (spec.input_size() != obs_dim + act_dim || spec.output_size() != 1) {
        throw StartupError("policy file " + path + ": its critic does not fit the task (observation " +
                           std::to_string(obs_dim) + " + action " + std::to_string(act_dim) + " -> 1)");
      }
      return CriticProbe(std::move(n.network), act_dim);
    }
    return std::nullopt;
  }

  // Q at the normalised observation and the action; dQ/da into grad.
  double Value(const std::vector<float>& obs_normalised, const std::vector<float>& action, std::vector<float>& grad) {
    const auto obs = static_cast<Eigen::Index>(obs_normalised.size());
    input_.resize(obs + act_dim_, 1);
    input_.topRows(obs) = Eigen::Map<const nn::Matrix>(obs_normalised.data(), obs, 1);
    input_.bottomRows(act_dim_) = Eigen::Map<const nn::Matrix>(action.data(), act_dim_, 1);
    const double q = critic_.Forward(input_, ws_)(0, 0);
    critic_.Backward(nn::Matrix::Ones(1, 1), ws_, /*accumulate_params=*/false);
    grad.assign(ws_.input_grad.data() + obs, ws_.input_grad.data() + obs + act_dim_);
    return q;
  }

 private:
  CriticProbe(nn::Mlp critic, int act_dim) : critic_(std::move(critic)), act_dim_(act_dim) {}
  nn::Mlp critic_;
  Eigen::Index act_dim_;
  nn::Matrix input_;
  nn::MlpWorkspace ws_;
};

// One CSV row of an episode's end; the goal and offset columns are empty
// where the task has no socket (slot).
std::string EpisodeRow(const train::EpisodeEnd& end, const sim::Environment& env) {
  char row[256];
  int n = std::snprintf(row, sizeof(row), "%d,%llu,%d,%d,%.6f", end.episode, static_cast<unsigned long long>(end.seed),
                        end.success ? 1 : 0, end.steps, end.shaped);
  if (const auto* insertion = dynamic_cast<const sim::InsertionEnv*>(&env)) {
    const auto offset = insertion->TipOffsetFromGoal();
    std::snprintf(row + n, sizeof(row) - static_cast<size_t>(n), ",%.3f,%.3f,%.3f,%.3f\n",
                  1000.0 * insertion->ComputeRewards().goal_distance, 1000.0 * offset[0], 1000.0 * offset[1],
                  1000.0 * offset[2]);
  } else {
    std::snprintf(row + n, sizeof(row) - static_cast<size_t>(n), ",,,,\n");
  }
  return row;
}

// The trace's header: the columns of TraceRow, then q and dq_da0.. when the
// policy file holds a critic.
std::string TraceHeader(const sim::Environment& env, bool with_critic) {
  std::string header = "episode,step";
  for (int i = 0; i < env.act_dim(); ++i) header += ",a" + std::to_string(i);
  header += ",shaped,success,goal_distance_mm,offset_x_mm,offset_y_mm,offset_z_mm";
  if (const auto* insertion = dynamic_cast<const sim::InsertionEnv*>(&env)) {
    for (const std::string& name : insertion->plug_joint_names()) header += "," + name;
  }
  if (with_critic) {
    header += ",q";
    for (int i = 0; i < env.act_dim(); ++i) header += ",dq_da" + std::to_string(i);
  }
  return header + "\n";
}

// One step: the action, then the state it led to (offsets in mm, the plug's
// joints in rad; empty where the task has no socket), without the line's end.
std::string TraceRow(const train::EpisodeStep& step, const sim::Environment& env) {
  std::string row = std::to_string(step.episode) + "," + std::to_string(step.step);
  char cell[64];
  for (float a : step.action) {
    std::snprintf(cell, sizeof(cell), ",%.4f", a);
    row += cell;
  }
  std::snprintf(cell, sizeof(cell), ",%.6f,%d", step.result.shaped_reward, step.result.success ? 1 : 0);
  row += cell;
  if (const auto* insertion = dynamic_cast<const sim::InsertionEnv*>(&env)) {
    const auto offset = insertion->TipOffsetFromGoal();
    std::snprintf(cell, sizeof(cell), ",%.3f,%.3f,%.3f,%.3f", 1000.0 * insertion->ComputeRewards().goal_distance,
                  1000.0 * offset[0], 1000.0 * offset[1], 1000.0 * offset[2]);
    row += cell;
    for (double q : insertion->PlugJointPositions()) {
      std::snprintf(cell, sizeof(cell), ",%.4f", q);
      row += cell;
    }
  } else {
    row += ",,,,";
  }
  return row;
}

// The critic's columns: Q(s, a) of the step's observation and action, and dQ/da.
std::string CriticCells(double q, const std::vector<float>& grad) {
  char cell[64];
  std::snprintf(cell, sizeof(cell), ",%.5f", q);
  std::string cells = cell;
  for (float g : grad) {
    std::snprintf(cell, sizeof(cell), ",%.5f", g);
    cells += cell;
  }
  return cells;
}

void WriteOutput(const char* flag, const std::string& path, const std::string& text) {
  try {
    WriteFileAtomically(path, text);
  } catch (const std::runtime_error& e) {
    throw StartupError(std::string(flag) + ": " + e.what());
  }
}

}  // namespace

EvalResult EvaluatePolicy(const EvalOptions& options) {
  options.Validate();
  auto env = sim::MakeEnvironment(options.task);  // throws naming --task
  const core::Policy policy = core::LoadPolicyFile(options.policy, env->obs_dim(), env->act_dim());
  std::optional<CriticProbe> critic;
  if (!options.trace.empty()) critic = CriticProbe::FromFile(options.policy, env->obs_dim(), env->act_dim());
  nn::MlpWorkspace ws;
  std::vector<float> acted_on;  // the observation of the latest action (the trace's Q is at it)
  const train::ActFn act = [&](const std::vector<float>& obs, std::vector<float>& action) {
    if (critic) acted_on = obs;
    policy.Act(obs, action, ws);
  };
  train::TrainConfig c;  // Evaluate reads the task and the reward of its return
  c.task = options.task;
  c.reward = options.reward;
  EvalResult r;
  r.episodes = options.episodes;
  r.first_episode_seed = train::FinalEvaluationSeed(options.seed);
  std::string csv = "episode,seed,success,steps,final_shaped,goal_distance_mm,offset_x_mm,offset_y_mm,offset_z_mm\n";
  std::string trace = TraceHeader(*env, critic.has_value());
  std::vector<float> grad;
  train::EvaluationHooks hooks;
  if (!options.episodes_csv.empty()) {
    hooks.on_end = [&](const train::EpisodeEnd& end, const sim::Environment& e) { csv += EpisodeRow(end, e); };
  }
  if (!options.trace.empty()) {
    hooks.on_step = [&](const train::EpisodeStep& step, const sim::Environment& e) {
      trace += TraceRow(step, e);
      if (critic) trace += CriticCells(critic->Value(policy.normalizer.Applied(acted_on), step.action, grad), grad);
      trace += "\n";
    };
  }
  const train::CurvePoint p =
      train::Evaluate(c, act, *env, options.episodes, r.first_episode_seed, &r.mean_success_steps, hooks);
  if (!options.episodes_csv.empty()) WriteOutput("--episodes-csv", options.episodes_csv, csv);
  if (!options.trace.empty()) WriteOutput("--trace", options.trace, trace);
  r.success_rate = p.success_rate;
  r.successes = static_cast<int32_t>(std::lround(p.success_rate * options.episodes));
  r.mean_shaped = p.mean_shaped;
  r.mean_return = p.mean_return;
  return r;
}

std::string FormatEvalResult(const EvalOptions& options, const EvalResult& r) {
  char line[400];
  std::snprintf(line, sizeof(line),
                "%s on %s: %.1f%% success (%d of %d episodes, seed %ld), %.1f steps per successful episode, "
                "shaped reward at the end %.3f, mean %s return %.2f",
                options.policy.c_str(), options.task.c_str(), 100.0 * r.success_rate, r.successes, r.episodes,
                static_cast<long>(options.seed), r.mean_success_steps, r.mean_shaped,
                std::string(core::Name(options.reward)).c_str(), r.mean_return);
  return line;
}

nlohmann::json EvalResultJson(const EvalOptions& options, const EvalResult& r) {
  return {{"policy", options.policy},
          {"task", options.task},
          {"env", "sim"},
          {"seed", options.seed},
          {"episodes", r.episodes},
          {"successes", r.successes},
          {"success_rate", r.success_rate},
          {"mean_success_steps", r.mean_success_steps},
          {"mean_final_shaped", r.mean_shaped},
          {"reward", std::string(core::Name(options.reward))},
          {"mean_return", r.mean_return}};
}

}  // namespace ddpgfd::eval
