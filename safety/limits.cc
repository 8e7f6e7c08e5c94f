#include "safety/limits.h"

#include <cmath>

namespace ddpgfd::safety {

std::string JointLimits::Check() const {
  if (!(soft_margin > hard_margin && hard_margin >= 0.0)) return "soft_margin must exceed hard_margin >= 0";
  for (size_t j = 0; j < kJoints; ++j) {
    const std::string at = "joint " + std::to_string(j) + ": ";
    for (double v : {q_min[j], q_max[j], v_max[j], a_max[j], j_max[j]}) {
      if (!std::isfinite(v)) return at + "a limit that is not finite";
    }
    if (!(q_max[j] - q_min[j] > 2.0 * soft_margin)) return at + "range narrower than the soft margins";
    if (!(v_max[j] > 0.0 && a_max[j] > 0.0 && j_max[j] > 0.0)) return at + "velocity, acceleration and jerk limits must be > 0";
  }
  return "";
}

JointLimits SawyerLimits(double velocity_fraction) {
  JointLimits l;
  l.q_min = {-3.0503, -3.8095, -3.0426, -3.0439, -2.9761, -2.9761, -4.7124};
  l.q_max = {3.0503, 2.2736, 3.0426, 3.0439, 2.9761, 2.9761, 4.7124};
  const JointArray urdf_velocity{1.74, 1.328, 1.957, 1.957, 3.485, 3.485, 4.545};
  for (size_t j = 0; j < kJoints; ++j) {
    l.v_max[j] = velocity_fraction * urdf_velocity[j];
    l.a_max[j] = 10.0;
    l.j_max[j] = 5000.0;
  }
  return l;
}

}  // namespace ddpgfd::safety
