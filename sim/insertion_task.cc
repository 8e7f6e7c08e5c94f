#include "sim/insertion_task.h"

#include <map>

#include "common/error.h"

namespace ddpgfd::sim {

namespace {

std::map<std::string, InsertionTaskSpec> MakeTasks() {
  std::map<std::string, InsertionTaskSpec> tasks;
  {
    // Peg-in-hole: two tip sites on the peg's axis (its spin does not matter).
    // Start: c ~ 0.3 (r = 0 at 1/beta = 0.33); r = 1 at c = 0.012, about eps.
    InsertionTaskSpec t;
    t.name = "peg";
    t.model_file = "peg.xml";
    t.plug_file = "peg_plug.xml";
    t.plug_body = "plug";
    t.tips = {"tip0", "tip1"};
    t.goals = {"goal0", "goal1"};
    t.openings = {"opening0", "opening1"};
    t.w_goal = {1.0, 1.0};
    t.w_open = {1.0, 1.0};
    t.sparse_eps = 0.01;
    t.shaped_alpha = 0.3;
    t.shaped_beta = 3.0;
    tasks[t.name] = t;
  }
  return tasks;
}

const std::map<std::string, InsertionTaskSpec>& Tasks() {
  static const auto tasks = MakeTasks();
  return tasks;
}

}  // namespace

bool IsInsertionTask(const std::string& name) { return Tasks().count(name) > 0; }

const InsertionTaskSpec& GetInsertionTask(const std::string& name) {
  auto it = Tasks().find(name);
  if (it == Tasks().end()) {
    std::string names;
    for (const auto& [n, t] : Tasks()) names += (names.empty() ? "" : ", ") + n;
    throw StartupError("--task: unknown task '" + name + "' (slot, " + names + ")");
  }
  return it->second;
}

}  // namespace ddpgfd::sim
