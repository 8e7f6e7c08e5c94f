#include "tools/robot/robot_demos.h"

#include <spdlog/spdlog.h>

#include "common/error.h"
#include "common/seed.h"
#include "sim/insertion_demonstrator.h"

namespace ddpgfd::robot_tools {

core::DemoSet RecordRobotDemos(bus::Bus& bus, const RobotDemoOptions& o) {
  if (o.count < 1) throw StartupError("--count: must be >= 1");
  actor::RobotEnvironment env(bus, o.task, o.actor_id, o.robot);
  sim::InsertionDemonstrator demonstrator(sim::GetInsertionTask(o.task));
  core::DemoSet set;
  set.task = o.task;
  int aborted = 0;
  while (static_cast<int>(set.episodes.size()) < o.count) {
    if (set.attempts >= 3 * o.count) {
      throw StartupError("demos --robot: the demonstrator succeeded only " + std::to_string(set.episodes.size()) +
                         " times in " + std::to_string(set.attempts) + " episodes on the robot");
    }
    const uint64_t episode_seed = DeriveSeed(o.seed, "robot-demonstrations", static_cast<uint64_t>(set.attempts++));
    demonstrator.Reset(episode_seed);
    std::vector<float> obs = env.Reset(episode_seed);
    core::Episode episode;
    bool success = false, dropped = false;
    for (int t = 0; t < env.max_steps(); ++t) {
      std::vector<float> a = demonstrator.Act(obs);
      const sim::StepResult r = env.Step(a);
      if (r.aborted) {
        dropped = true;
        break;
      }
      episode.steps.push_back({obs, a, r.sparse_reward, r.shaped_reward});
      obs = r.obs;
      if (r.terminated || r.truncated) {
        episode.terminated = r.terminated;
        success = r.success;
        break;
      }
    }
    if (dropped) {
      ++aborted;
      --set.attempts;  // not the demonstrator's failure
      if (aborted > o.count) throw StartupError("demos --robot: " + std::to_string(aborted) + " episodes aborted (see the log)");
      continue;
    }
    episode.final_obs = obs;
    spdlog::info("robot demonstration {}: {} after {} steps", set.attempts, success ? "inserted" : "not inserted",
                 episode.steps.size());
    if (success) set.episodes.push_back(std::move(episode));
  }
  return set;
}

}  // namespace ddpgfd::robot_tools
