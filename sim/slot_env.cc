#include "sim/slot_env.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace ddpgfd::sim {

std::vector<float> SlotEnv::Reset(uint64_t seed) {
  std::mt19937_64 rng(seed);
  x_ = std::uniform_real_distribution<float>(-0.8f, 0.8f)(rng);
  y_ = std::uniform_real_distribution<float>(0.3f, 0.8f)(rng);
  steps_ = 0;
  return {x_, y_};
}

float SlotEnv::Shaped(float x, float y) {
  if (y >= 0.0f) {
    const float d_gap = std::hypot(x, y);
    return 0.5f * (1.0f - std::min(1.0f, d_gap / 1.5f));
  }
  return 0.5f + 0.5f * std::min(1.0f, -y / -kGoalDepth);
}

StepResult SlotEnv::Step(const std::vector<float>& action) {
  const float dx = std::clamp(action.at(0), -1.0f, 1.0f) * kStep;
  const float dy = std::clamp(action.at(1), -1.0f, 1.0f) * kStep;
  float nx = x_ + dx, ny = y_ + dy;
  if (y_ >= 0.0f) {
    nx = std::clamp(nx, -1.0f, 1.0f);
    if (ny < 0.0f) {
      // Crossing the wall: only through the gap (where the path meets y = 0).
      const float t = y_ / (y_ - ny);
      const float cross_x = x_ + t * (nx - x_);
      if (std::abs(cross_x) >= kHalfGap) ny = 0.0f;  // blocked: slide along the wall
    }
    ny = std::min(ny, 1.0f);
  }
  if (ny < 0.0f) {  // inside the channel: its walls and floor hold the mass
    nx = std::clamp(nx, -kHalfGap + 1e-4f, kHalfGap - 1e-4f);
    ny = std::max(ny, kFloor);
  }
  x_ = nx;
  y_ = ny;
  ++steps_;
  StepResult r;
  r.obs = {x_, y_};
  r.success = y_ <= kGoalDepth;
  r.terminated = r.success;
  r.truncated = steps_ >= kMaxSteps;
  r.sparse_reward = r.success ? core::kSparseGoalReward : 0.0f;
  r.shaped_reward = Shaped(x_, y_);
  return r;
}

void SlotDemonstrator::Reset(uint64_t seed) {
  rng_.seed(seed);
  speed_ = std::uniform_real_distribution<float>(0.6f, 1.0f)(rng_);
  // One demonstration in five overshoots the gap first and corrects.
  aim_x_ = std::uniform_real_distribution<float>(0.0f, 1.0f)(rng_) < 0.2f
               ? std::uniform_real_distribution<float>(-0.15f, 0.15f)(rng_)
               : 0.0f;
  phase_ = 0;
}

std::vector<float> SlotDemonstrator::Act(const std::vector<float>& obs) {
  const float x = obs.at(0), y = obs.at(1);
  std::normal_distribution<float> wobble(0.0f, 0.08f);
  // Waypoints: above the gap (maybe off by aim_x_), then exactly above it, then down.
  float tx = aim_x_, ty = 0.12f;
  if (phase_ == 0 && std::abs(x - tx) < 0.03f && std::abs(y - ty) < 0.05f) phase_ = aim_x_ != 0.0f ? 1 : 2;
  if (phase_ == 1) {
    tx = 0.0f;
    if (std::abs(x) < 0.02f) phase_ = 2;
  }
  if (phase_ == 2) {
    tx = 0.0f;
    ty = -0.3f;
  }
  const float gain = 1.0f / SlotEnv::kStep;  // P-controller: reach the waypoint in one step if allowed
  float ax = std::clamp(gain * (tx - x) * speed_ + wobble(rng_), -1.0f, 1.0f);
  float ay = std::clamp(gain * (ty - y) * speed_ + wobble(rng_), -1.0f, 1.0f);
  if (phase_ == 2 && y > 0.0f && std::abs(x) > 0.02f) ay = std::max(ay, 0.0f);  // line up before descending
  return {ax, ay};
}

}  // namespace ddpgfd::sim
