#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/reward_kind.h"

namespace ddpgfd::sim {

struct StepResult {
  std::vector<float> obs;
  float sparse_reward = 0.0f;  // the paper's: +10 at the goal, else 0
  float shaped_reward = 0.0f;  // in [0, 1], rises towards the goal
  // What ends an episode depends on the reward that trains: see EndOfEpisode.
  bool terminated = false;     // goal reached (= success)
  bool truncated = false;      // time limit reached (whether or not the goal is)
  bool success = false;
  // The episode cannot go on and is not data (a robot's gate faulted or
  // restarted, its state went stale, the actor is stopping): drop it.
  bool aborted = false;
};

// How a step ends the episode (docs/SIMULATION.md "When an episode ends").
// Sparse reward: reaching the goal ends the episode and is terminal -- the +10
// is all there is, nothing after it is bootstrapped. Shaped reward: reaching
// the goal is never terminal and training episodes run on to the time limit
// (which bootstraps), so that staying at the goal, which pays the most per
// step, is worth the most: were success terminal, hovering just outside the
// goal would earn a reward every step for the rest of the episode and the
// insertion itself a single one. Evaluation episodes (`stop_at_goal`) stop at
// the goal whatever trains, since success is what they measure; under the
// shaped reward that stop is still not terminal.
struct EpisodeEnd {
  bool over = false;      // the episode stops after this step
  bool terminal = false;  // and its last state is terminal: no bootstrap past it
};
inline EpisodeEnd EndOfEpisode(const StepResult& r, core::RewardKind reward, bool stop_at_goal = false) {
  const bool terminal = r.terminated && core::EndsOnSuccess(reward);
  return {terminal || r.truncated || (stop_at_goal && r.terminated), terminal};
}

// A task the actor runs: continuous actions in [-1, 1]^act_dim.
class Environment {
 public:
  virtual ~Environment() = default;
  virtual std::string name() const = 0;
  virtual int obs_dim() const = 0;
  virtual int act_dim() const = 0;
  virtual int max_steps() const = 0;
  virtual std::vector<float> Reset(uint64_t seed) = 0;
  virtual StepResult Step(const std::vector<float>& action) = 0;
  // The weights version that acts from now on (a robot stamps its commands with it).
  virtual void SetPolicyVersion(int64_t /*version*/) {}
  // From another thread: a blocking Reset or Step returns soon (Step aborted).
  virtual void Interrupt() {}
};

// A scripted demonstrator for a task: acts from the true state, imperfectly.
class Demonstrator {
 public:
  virtual ~Demonstrator() = default;
  virtual void Reset(uint64_t seed) = 0;
  virtual std::vector<float> Act(const std::vector<float>& obs) = 0;
};

// "slot" (no MuJoCo) or an insertion task (peg, drive, clip, cable; MuJoCo);
// throws StartupError naming --task for an unknown name.
std::unique_ptr<Environment> MakeEnvironment(const std::string& task);
std::unique_ptr<Demonstrator> MakeDemonstrator(const std::string& task);

}  // namespace ddpgfd::sim
