#include "tools/demos/demo_recorder.h"

#include "common/seed.h"

#include "common/error.h"
#include "sim/environment.h"
#include "sim/insertion_env.h"
#include "sim/trajectory_follower.h"

namespace ddpgfd::demos {

namespace {

// Runs `act` in `env` from `obs` until the episode ends.
template <typename Act>
core::Episode RunEpisode(sim::Environment& env, std::vector<float> obs, Act&& act, bool* success) {
  core::Episode episode;
  *success = false;
  for (int t = 0; t < env.max_steps(); ++t) {
    const auto a = act(obs);
    const sim::StepResult r = env.Step(a);
    episode.steps.push_back({obs, a, r.sparse_reward, r.shaped_reward});
    obs = r.obs;
    if (r.terminated || r.truncated) {
      episode.terminated = r.terminated;
      *success = r.success;
      break;
    }
  }
  episode.final_obs = obs;
  return episode;
}

}  // namespace

core::DemoSet RecordDemos(const std::string& task, int count, uint64_t seed) {
  core::DemoSet set;
  set.task = task;
  auto env = sim::MakeEnvironment(task);
  auto demonstrator = sim::MakeDemonstrator(task);
  while (static_cast<int>(set.episodes.size()) < count) {
    if (set.attempts >= 3 * count) {
      throw StartupError("demos: the " + task + " demonstrator succeeded only " + std::to_string(set.episodes.size()) +
                         " times in " + std::to_string(set.attempts) + " attempts");
    }
    const uint64_t episode_seed = DeriveSeed(seed, "demonstrations", static_cast<uint64_t>(set.attempts++));
    demonstrator->Reset(episode_seed);
    bool success = false;
    auto episode = RunEpisode(*env, env->Reset(episode_seed), [&](const std::vector<float>& o) { return demonstrator->Act(o); },
                              &success);
    if (success) set.episodes.push_back(std::move(episode));
  }
  return set;
}

core::Episode EpisodeFromTrajectory(const std::string& task, const std::vector<std::array<double, 7>>& trajectory,
                                     uint64_t reset_seed) {
  if (trajectory.empty()) throw StartupError("demos: empty trajectory");
  sim::InsertionEnv env(sim::GetInsertionTask(task));
  env.Reset(reset_seed);
  sim::TrajectoryFollower follower(trajectory, sim::InsertionEnv::kControlPeriod, sim::InsertionEnv::kActionScale);
  bool success = false;
  return RunEpisode(env, env.SetArmPose(trajectory.front()), [&](const std::vector<float>& o) { return follower.Act(o); },
                    &success);
}

}  // namespace ddpgfd::demos
