#include "sim/trajectory_follower.h"

#include <algorithm>
#include <stdexcept>

namespace ddpgfd::sim {

TrajectoryFollower::TrajectoryFollower(std::vector<ArmQ> reference, double period, double action_scale)
    : reference_(std::move(reference)), period_(period), action_scale_(action_scale) {
  if (reference_.empty()) throw std::invalid_argument("TrajectoryFollower: empty reference");
}

std::vector<float> TrajectoryFollower::Act(const std::vector<float>& obs) {
  const ArmQ& target = reference_[std::min(step_ + 1, reference_.size() - 1)];
  std::vector<float> action(7);
  for (size_t j = 0; j < 7; ++j) {
    const double velocity = (target[j] - static_cast<double>(obs[j])) / period_;  // Kp = 1 / period
    action[j] = static_cast<float>(std::clamp(velocity / action_scale_, -1.0, 1.0));
  }
  ++step_;
  return action;
}

std::vector<ArmQ> ResampleTrajectory(const RecordedTrajectory& trajectory, double period) {
  const auto& t = trajectory.time;
  if (t.empty() || t.size() != trajectory.q.size()) throw std::invalid_argument("recorded trajectory: no points");
  for (size_t i = 1; i < t.size(); ++i) {
    if (!(t[i] > t[i - 1])) throw std::invalid_argument("recorded trajectory: times must increase");
  }
  std::vector<ArmQ> out;
  size_t k = 0;
  for (double now = t.front(); now <= t.back() + 1e-9; now += period) {
    while (k + 1 < t.size() && t[k + 1] < now) ++k;
    if (k + 1 >= t.size()) {
      out.push_back(trajectory.q.back());
      break;
    }
    const double u = std::clamp((now - t[k]) / (t[k + 1] - t[k]), 0.0, 1.0);
    ArmQ q{};
    for (size_t j = 0; j < 7; ++j) q[j] = (1.0 - u) * trajectory.q[k][j] + u * trajectory.q[k + 1][j];
    out.push_back(q);
  }
  return out;
}

}  // namespace ddpgfd::sim
