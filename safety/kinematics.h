#pragma once

#include <Eigen/Core>

#include "safety/limits.h"

namespace ddpgfd::safety {

using Vector3 = Eigen::Vector3d;
using Jacobian = Eigen::Matrix<double, 3, kJoints>;

// The Sawyer's kinematic chain (../shared/facts/sawyer.md, the same numbers
// as sim/models/sawyer.xml): per joint, the child body's offset and
// orientation in its parent, then a rotation about the child's local z. Pure
// and allocation-free (fixed-size Eigen), for the gate's Cartesian limits;
// tests check it against MuJoCo's own kinematics of the model.

// The tool point (flange + R_flange * tool_offset) in the arm's base frame,
// and its translational Jacobian d p / d q (column i: z_i x (p - o_i)).
void ToolPointAndJacobian(const JointArray& q, const Vector3& tool_offset, Vector3* p, Jacobian* J);

// The flange's position and orientation (rotation matrix) in the base frame.
void FlangePose(const JointArray& q, Vector3* p, Eigen::Matrix3d* R);

}  // namespace ddpgfd::safety
