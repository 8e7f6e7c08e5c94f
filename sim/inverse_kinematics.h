#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <vector>

namespace ddpgfd::sim {

using ArmQ = std::array<double, 7>;

// Where a site should be (world frame, m).
struct SiteTarget {
  int site = -1;
  std::array<double, 3> pos{};
  double weight = 1.0;
};

struct IkOptions {
  int max_iterations = 200;
  double tolerance = 2e-5;   // m: largest site error accepted
  double damping = 1e-2;     // lambda of the damped least squares
  double max_step = 0.1;     // rad: largest joint change per iteration
  double rest_gain = 0.02;   // pull towards the rest posture, in the null space
};

struct IkResult {
  ArmQ q{};
  double error = 0;  // largest site error at q (m)
  bool converged = false;
};

// Joint angles of the arm (the model's first 7 joints) that put every site at
// its target: damped least squares on the stacked site Jacobians (mj_jacSite),
// starting from q0, with a pull towards `rest` in the Jacobian's null space,
// within the joint ranges. `scratch` is overwritten (its other joints are kept).
IkResult SolveIk(const mjModel* model, mjData* scratch, const ArmQ& q0, const std::vector<SiteTarget>& targets,
                 const ArmQ& rest, const IkOptions& options = {});

}  // namespace ddpgfd::sim
