#include "tools/train/task_defaults.h"

#include <map>
#include <sstream>

namespace ddpgfd::train {

namespace {

std::map<std::string, std::vector<TaskDefault>> MakeDefaults() {
  // Peg, measured (docs/RESULTS.md): gamma 0.9 (at 0.97 Q diverged; a 30-step
  // episode needs no longer horizon), eps_D 1.0 (90% sooner than at 0.1), layer
  // norm in the critic (what made DDPGfD learn peg on every seed), and a run
  // long enough to get there at 40 updates per step.
  const auto insertion = [](int64_t env_steps) {
    return std::vector<TaskDefault>{
        {"learner.gamma", 0.9},
        {"learner.eps_demo", 1.0},
        {"learner.critic_layer_norm", true},
        {"env-steps", env_steps},
        {"eval-every", int64_t{2500}},
    };
  };
  // Peg adds a decaying behaviour-cloning term (not the paper's; DAPG-style):
  // weight 10,000 halving every 100,000 updates (10 by ~25,000 env steps), no
  // Q filter. Measured in-process at 40 updates per step (docs/RESULTS.md):
  // >= 90% within 15,000-30,000 env steps on 6 of 6 seeds, 100% at 40,000;
  // W0 = 1,000 missed on 2 of 8 seeds, and the paper's DDPGfD took
  // 35,000-80,000 on 3 of 5 and did not get there within 40,000 on 2. So peg's
  // run is 40,000 env steps. On drive and clip (W0 1,000, one seed each) the
  // term showed no gain: those keep the paper's DDPGfD. bench/run paper pins
  // the paper's method on every task (--learner.bc_weight 0).
  std::vector<TaskDefault> peg = insertion(40000);
  peg.insert(peg.end(), {{"learner.bc_weight", 10000.0}, {"learner.bc_halflife", 100000.0}, {"learner.q_filter", false}});
  // Drive, clip and cable start from peg's settings (the same arm, rewards and
  // episode length); bench/run paper measures them per task.
  return {{"slot", {}}, {"peg", peg}, {"drive", insertion(100000)}, {"clip", insertion(100000)},
          {"cable", insertion(100000)}};
}

}  // namespace

const std::vector<TaskDefault>& TaskDefaults(const std::string& task) {
  static const auto defaults = MakeDefaults();
  static const std::vector<TaskDefault> none;
  const auto it = defaults.find(task);
  return it == defaults.end() ? none : it->second;
}

std::vector<std::string> ApplyTaskDefaults(ConfigRegistry& registry, const std::string& task) {
  std::vector<std::string> applied;
  for (const TaskDefault& d : TaskDefaults(task)) {
    if (!registry.ApplyDefault(d.key, d.value)) continue;
    std::ostringstream line;
    line << d.key << " = ";
    std::visit([&line](const auto& v) { line << std::boolalpha << v; }, d.value);
    applied.push_back(line.str());
  }
  return applied;
}

}  // namespace ddpgfd::train
