#include "safety/kinematics.h"

#include <Eigen/Geometry>

#include <array>

namespace ddpgfd::safety {

namespace {

struct Link {
  double px, py, pz;      // offset in the parent body (m)
  double qw, qx, qy, qz;  // orientation in the parent body
};

// l0 ... l6 (sawyer.md); the flange sits 0.0245 m along l6's z.
constexpr std::array<Link, kJoints> kChain{{
    {0, 0, 0.08, 1, 0, 0, 0},
    {0.081, 0.05, 0.237, 0.5, -0.5, 0.5, 0.5},
    {0, -0.14, 0.1425, 0.7071068, 0.7071068, 0, 0},
    {0, -0.042, 0.26, 0.7071068, -0.7071068, 0, 0},
    {0, -0.125, -0.1265, 0.7071068, 0.7071068, 0, 0},
    {0, 0.031, 0.275, 0.7071068, -0.7071068, 0, 0},
    {0, -0.11, 0.1053, 0.0616, 0.0616, -0.7044, 0.7044},
}};
constexpr double kFlangeZ = 0.0245;

// Walks the chain; origins and z axes of every joint frame when asked.
void Chain(const JointArray& q, Vector3* p_flange, Eigen::Matrix3d* R_flange, std::array<Vector3, kJoints>* origins,
           std::array<Vector3, kJoints>* axes) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Vector3 p = Vector3::Zero();
  for (size_t i = 0; i < kJoints; ++i) {
    const Link& l = kChain[i];
    p += R * Vector3(l.px, l.py, l.pz);
    R = R * Eigen::Quaterniond(l.qw, l.qx, l.qy, l.qz).normalized().toRotationMatrix();
    if (origins != nullptr) (*origins)[i] = p;
    if (axes != nullptr) (*axes)[i] = R.col(2);
    R = R * Eigen::AngleAxisd(q[i], Vector3::UnitZ()).toRotationMatrix();
  }
  *p_flange = p + R * Vector3(0, 0, kFlangeZ);
  *R_flange = R;
}

}  // namespace

void FlangePose(const JointArray& q, Vector3* p, Eigen::Matrix3d* R) { Chain(q, p, R, nullptr, nullptr); }

void ToolPointAndJacobian(const JointArray& q, const Vector3& tool_offset, Vector3* p, Jacobian* J) {
  std::array<Vector3, kJoints> origins, axes;
  Vector3 flange;
  Eigen::Matrix3d R;
  Chain(q, &flange, &R, &origins, &axes);
  *p = flange + R * tool_offset;
  for (int i = 0; i < kJoints; ++i) J->col(i) = axes[static_cast<size_t>(i)].cross(*p - origins[static_cast<size_t>(i)]);
}

}  // namespace ddpgfd::safety
