#include "sim/insertion_task.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/error.h"

namespace ddpgfd::sim {

namespace {

// c_one = eps / 2: the shaped reward is at its maximum only well inside the
// goal, so that no state outside it pays as much per step as being inserted
// (at c = eps it is ~0.86; with c_one above eps, hovering just outside the goal
// paid the full reward: docs/SIMULATION.md "When an episode ends").
InsertionTaskSpec Task(const std::string& name, int sites, double eps, double c_zero) {
  const double c_one = eps / 2.0;
  InsertionTaskSpec t;
  t.name = name;
  t.model_file = name + ".xml";
  t.plug_file = name + "_plug.xml";
  t.plug_body = "plug";
  for (int i = 0; i < sites; ++i) {
    t.tips.push_back("tip" + std::to_string(i));
    t.goals.push_back("goal" + std::to_string(i));
    t.openings.push_back("opening" + std::to_string(i));
    t.w_goal.push_back(1.0);
    t.w_open.push_back(1.0);
  }
  t.sparse_eps = eps;
  // Shaped: r = 0 where c_o + c_g >= c_zero (beyond the start), r = 1 where
  // it is <= c_one: beta = 1 / c_zero, alpha = 1 / ln(c_zero / c_one).
  t.shaped_beta = 1.0 / c_zero;
  t.shaped_alpha = 1.0 / std::log(c_zero / c_one);
  return t;
}

std::map<std::string, InsertionTaskSpec> MakeTasks() {
  std::map<std::string, InsertionTaskSpec> tasks;
  // Peg: two sites on the axis (its spin does not matter). Start c ~ 0.38.
  tasks["peg"] = Task("peg", 2, 0.01, 0.6);
  // Drive: three sites along the leading edge, so its turn about the axis
  // matters; the bay turns by up to +-0.3 rad. Start c ~ 0.6.
  tasks["drive"] = Task("drive", 3, 0.015, 0.9);
  tasks["drive"].socket_range_yaw = 0.3;
  // The paper's drive demonstrations were poor (its DDPGfD beat DDPG most
  // there): slower, a stop on the way, 3-5 mm off the slot when arriving
  // above it and a correction, more wobble. Still inside the 30-step episode.
  tasks["drive"].demo = {.speed_min = 1.0, .speed_max = 1.12, .wobble_max = 0.003, .overshoot_probability = 0.0,
                         .hesitations = 1, .miss_min = 0.003, .miss_max = 0.005};
  // Clip: both prong tips and the body's end. Start c ~ 0.56.
  tasks["clip"] = Task("clip", 3, 0.012, 0.85);
  // Cable: the plug at the cable's end, two sites on its axis. Start c ~ 0.3.
  tasks["cable"] = Task("cable", 2, 0.01, 0.6);
  return tasks;
}

const std::map<std::string, InsertionTaskSpec>& Tasks() {
  static const auto tasks = MakeTasks();
  return tasks;
}

}  // namespace

double ShapedReward(const InsertionTaskSpec& spec, double goal, double opening_to_goal, double to_opening) {
  // c_g = min(goal, |g - o|); c_o = I(c_g >= |g - o|) |o - x|.
  const double c_g = std::min(goal, opening_to_goal);
  const double c_o = c_g >= opening_to_goal ? to_opening : 0.0;
  const double c = std::max(c_o + c_g, 1e-9);  // at the goal itself log(0) would be -inf: r = 1 either way
  return std::clamp(-spec.shaped_alpha * std::log(spec.shaped_beta * c), 0.0, 1.0);
}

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
