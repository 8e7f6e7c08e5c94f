#pragma once

#include <vector>

#include "sim/inverse_kinematics.h"

namespace ddpgfd::sim {

// The paper's demonstration path: a joint-position trajectory, one point per
// control step, becomes agent actions through a joint-space P-controller,
//   a_t = clip(Kp (q_ref[t+1] - q_t) / action_scale, -1, 1),  Kp = 1 / period,
// so the transitions are in the agent's own action space. Past the end it
// holds the last point.
class TrajectoryFollower {
 public:
  TrajectoryFollower() = default;
  TrajectoryFollower(std::vector<ArmQ> reference, double period, double action_scale);

  // obs[0, 7) are the joint positions.
  std::vector<float> Act(const std::vector<float>& obs);
  size_t step() const { return step_; }
  size_t length() const { return reference_.size(); }
  const std::vector<ArmQ>& reference() const { return reference_; }

 private:
  std::vector<ArmQ> reference_;
  double period_ = 1.0, action_scale_ = 1.0;
  size_t step_ = 0;
};

// A trajectory as a robot records it: joint positions at their own times (s,
// increasing). Resampled at `period` from its first time by linear
// interpolation; throws std::invalid_argument when empty or not increasing.
struct RecordedTrajectory {
  std::vector<double> time;
  std::vector<ArmQ> q;
};
std::vector<ArmQ> ResampleTrajectory(const RecordedTrajectory& trajectory, double period);

}  // namespace ddpgfd::sim
