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
  const std::vector<TaskDefault> insertion{
      {"learner.gamma", 0.9},
      {"learner.eps_demo", 1.0},
      {"learner.critic_layer_norm", true},
      {"env-steps", int64_t{100000}},
      {"eval-every", int64_t{2500}},
  };
  // Drive, clip and cable start from peg's settings (the same arm, rewards and
  // episode length); bench/run paper measures them per task.
  return {{"slot", {}}, {"peg", insertion}, {"drive", insertion}, {"clip", insertion}, {"cable", insertion}};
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
