#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "sim/environment.h"

namespace ddpgfd::train {

// Not the paper's: interventions during training, in simulation. In a share
// of the training episodes the task's scripted demonstrator takes over from
// the agent at a random step and finishes the episode from the state the
// agent left, as a person with a spacemouse takes over where a policy dithers
// (HG-DAgger, Kelly et al. 2019; HIL-SERL, Luo et al. 2024). The trainer
// stores the demonstrator's part as a demonstration when it succeeds; why:
// DDPGfD's recorded demonstrations only ever start from the reset
// distribution, and a clip run that never learns is one whose own data never
// holds a push through the rib from the states its policy reaches
// (docs/RESULTS.md "Probe: resets"). A takeover puts such pushes, from those
// states, into the replay.
//
// When: each episode takes over with `probability`, at a step drawn
// uniformly from [0, max_steps) -- so the demonstrator meets the agent early
// (near the start), midway and at the socket alike, with no task-specific rule
// of when a policy is stuck. Its part has a time limit of its own, max_steps
// steps from the takeover (the demonstrator's plan, from wherever the arm is,
// is as long as from the start), and ends at the goal as a recorded
// demonstration does. The observation holds no clock, so an episode longer
// than max_steps is no different to the learner.
class Takeover {
 public:
  // probability 0: never; then nothing is drawn and no demonstrator is made.
  Takeover(const std::string& task, double probability, uint64_t seed);

  // A new training episode: draws whether, and at which step, to take over.
  void StartEpisode(int max_steps);
  // Whether the demonstrator acts at step `episode_step` (0-based) of the
  // episode; true from the takeover step to the episode's end. The first
  // true starts a fresh demonstration (the demonstrator plans from there).
  bool Acts(int episode_step);
  // True at the step the demonstrator takes over (after Acts said so).
  bool just_began() const { return just_began_; }
  std::vector<float> Act(const std::vector<float>& obs);
  // Whether the demonstrator's part is over after its latest step: at the
  // goal (`success`), or at its own time limit.
  bool PartOver(bool success) const { return success || steps_in_part_ >= max_steps_; }

  struct Counts {
    int64_t takeovers = 0;    // episodes the demonstrator took over
    int64_t successes = 0;    // of them, those it finished at the goal (stored as demonstrations)
    int64_t steps = 0;        // env steps the demonstrator acted
    int64_t demo_steps = 0;   // of them, the steps stored as demonstrations
  };
  const Counts& counts() const { return counts_; }
  // The trainer reports what became of the part that just ended.
  void PartStored(bool as_demonstration, int64_t steps);

 private:
  double probability_;
  uint64_t seed_;
  std::mt19937_64 rng_;
  std::unique_ptr<sim::Demonstrator> demonstrator_;
  int max_steps_ = 0;
  int at_step_ = -1;  // this episode's takeover step; -1: none
  int steps_in_part_ = 0;
  bool just_began_ = false;
  Counts counts_;
};

}  // namespace ddpgfd::train
