// The gate's own Sawyer kinematics against MuJoCo's kinematics of
// sim/models/sawyer.xml (an independent implementation of the same chain),
// and the Jacobian against finite differences.
#include <gtest/gtest.h>

#include <random>

#include "safety/kinematics.h"
#include "sim/mujoco_model.h"

namespace ddpgfd::safety {
namespace {

TEST(Kinematics, FlangeMatchesMujoco) {
  auto model = sim::LoadTaskModel(sim::ModelsDir(), "peg.xml", "peg_plug.xml");
  sim::DataPtr data(mj_makeData(model.get()));
  const int base = mj_name2id(model.get(), mjOBJ_BODY, "base"), flange = mj_name2id(model.get(), mjOBJ_BODY, "flange");
  ASSERT_GE(base, 0);
  ASSERT_GE(flange, 0);
  std::mt19937_64 rng(3);
  const JointLimits l = SawyerLimits();
  for (int trial = 0; trial < 200; ++trial) {
    JointArray q{};
    for (size_t j = 0; j < kJoints; ++j) {
      q[j] = std::uniform_real_distribution<double>(l.q_min[j], l.q_max[j])(rng);
      data->qpos[model->jnt_qposadr[j]] = q[j];  // the arm's joints come first
    }
    mj_kinematics(model.get(), data.get());
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> base_R(data->xmat + 9 * base);
    const Eigen::Map<const Vector3> base_p(data->xpos + 3 * base), flange_p(data->xpos + 3 * flange);
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> flange_R(data->xmat + 9 * flange);
    Vector3 p;
    Eigen::Matrix3d R;
    FlangePose(q, &p, &R);
    EXPECT_LT((p - base_R.transpose() * (flange_p - base_p)).norm(), 1e-6) << trial;
    EXPECT_LT((R - base_R.transpose() * flange_R).norm(), 1e-6) << trial;
  }
}

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  const JointArray q{0.3, -1.0, 0.2, 1.9, -0.4, 0.7, 1.0};
  const Vector3 tool(0.01, -0.02, 0.1);
  Vector3 p;
  Jacobian J;
  ToolPointAndJacobian(q, tool, &p, &J);
  for (int j = 0; j < kJoints; ++j) {
    JointArray a = q, b = q;
    a[static_cast<size_t>(j)] += 1e-6;
    b[static_cast<size_t>(j)] -= 1e-6;
    Vector3 pa, pb;
    Jacobian unused;
    ToolPointAndJacobian(a, tool, &pa, &unused);
    ToolPointAndJacobian(b, tool, &pb, &unused);
    EXPECT_LT(((pa - pb) / 2e-6 - J.col(j)).norm(), 1e-6) << j;
  }
}

}  // namespace
}  // namespace ddpgfd::safety
