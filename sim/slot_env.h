#pragma once

#include <random>

#include "sim/environment.h"

namespace ddpgfd::sim {

// The built-in task "slot": a point mass above a wall must enter a narrow slot
// in it and reach the slot's bottom. No MuJoCo.
//
//   y = 1.0  +--------------------------------------+
//            |  start: x in [-0.8, 0.8], y in [0.3, 0.8]
//   y = 0    |=================  ==================|   wall; gap |x| < kHalfGap
//   y = -0.3                   |goal|                   channel; goal y <= kGoalDepth
//
// Observation (2): x, y. Action (2): velocity in [-1, 1]^2, times kStep per step
// (kinematic: positions clamp at walls). Episode: kMaxSteps steps.
// Sparse reward: +10 on reaching the goal (which ends the episode under the
// sparse reward: EndOfEpisode). Shaped: in
// [0, 1]: 0.5 (1 - d_gap / 1.5) above the wall, 0.5 + 0.5 depth / |kGoalDepth| inside.
class SlotEnv final : public Environment {
 public:
  static constexpr float kHalfGap = 0.05f;
  static constexpr float kGoalDepth = -0.2f;
  static constexpr float kFloor = -0.3f;
  static constexpr float kStep = 0.1f;
  static constexpr int kMaxSteps = 30;

  std::string name() const override { return "slot"; }
  int obs_dim() const override { return 2; }
  int act_dim() const override { return 2; }
  int max_steps() const override { return kMaxSteps; }
  std::vector<float> Reset(uint64_t seed) override;
  StepResult Step(const std::vector<float>& action) override;

  static float Shaped(float x, float y);

 private:
  float x_ = 0, y_ = 0;
  int steps_ = 0;
};

// Flies to a point above the gap, then down into it, P-controlled towards
// waypoints like a person guiding the arm: speed varies per episode, the path
// wobbles, and now and then it overshoots and corrects.
class SlotDemonstrator final : public Demonstrator {
 public:
  void Reset(uint64_t seed) override;
  std::vector<float> Act(const std::vector<float>& obs) override;

 private:
  std::mt19937_64 rng_;
  float speed_ = 1.0f;
  float aim_x_ = 0.0f;  // offset of the approach point (the overshoot)
  int phase_ = 0;
};

}  // namespace ddpgfd::sim
