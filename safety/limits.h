#pragma once

#include <array>
#include <string>

namespace ddpgfd::safety {

constexpr int kJoints = 7;
using JointArray = std::array<double, kJoints>;

// The limit table the gate's pipeline works against (DESIGN.md "Safety").
// Pure data: no LCM, DDS or MuJoCo (scripts/check_layers holds it).
struct JointLimits {
  JointArray q_min{}, q_max{};  // the arm's joint range (rad)
  JointArray v_max{};           // commanded velocity never above (rad/s)
  JointArray a_max{};           // acceleration never above (rad/s^2)
  JointArray j_max{};           // jerk never above (rad/s^3)
  // Soft limits lie soft_margin inside the range: approaching one, velocity is
  // bounded by what can still stop before it; past one, only inward motion.
  double soft_margin = 0.10;  // rad
  // Past hard_margin inside the range the gate faults (the arm is where it
  // must never be commanded to).
  double hard_margin = 0.02;  // rad

  double soft_min(int j) const { return q_min[static_cast<size_t>(j)] + soft_margin; }
  double soft_max(int j) const { return q_max[static_cast<size_t>(j)] - soft_margin; }
  // "" when consistent, or which field is not (start-up turns it into an error).
  std::string Check() const;
};

// The Sawyer's limits (../shared/facts/sawyer.md: the public URDF's ranges and
// velocities) with velocity at `velocity_fraction` of the URDF's (a safe
// fraction while learning), acceleration 10 rad/s^2 and jerk 5000 rad/s^3
// (libfranka's limits for the FR3, ../shared/facts/realtime.md; the URDF
// gives none).
JointLimits SawyerLimits(double velocity_fraction = 0.5);

}  // namespace ddpgfd::safety
