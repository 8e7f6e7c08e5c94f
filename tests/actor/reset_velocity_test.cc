// The robot actor's reset motion (actor/robot_environment.h ResetVelocity):
// at rest on the last waypoint, full speed through the others.
#include <gtest/gtest.h>

#include <array>

#include "actor/robot_environment.h"

namespace ddpgfd::actor {
namespace {

using ArmQ = std::array<double, 7>;

TEST(ResetVelocity, TheLastWaypointIsAPControllerCappedPerJoint) {
  const ArmQ q{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  const ArmQ target{0.05, -0.05, 0.5, -0.5, 0.0, 0.001, 0.1};
  // gain 2/s, cap 0.4 rad/s: 2 * error, or +-0.4 where that is larger.
  const ArmQ qd = ResetVelocity(target, q.data(), /*last=*/true, 2.0, 0.4);
  const ArmQ expected{0.1, -0.1, 0.4, -0.4, 0.0, 0.002, 0.2};
  for (size_t j = 0; j < 7; ++j) EXPECT_NEAR(qd[j], expected[j], 1e-12) << j;
}

TEST(ResetVelocity, AnIntermediateWaypointIsPassedAtFullSpeedAlongTheChord) {
  const ArmQ q{0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  // Errors 0.02, -0.01, 0, 0.005, 0, 0, -0.02: a 1 cm waypoint's few hundredths of a radian,
  // where the P-controller (gain 2) would ask for at most 0.04 rad/s.
  const ArmQ wp{0.12, 0.09, 0.1, 0.105, 0.1, 0.1, 0.08};
  const ArmQ qd = ResetVelocity(wp, q.data(), /*last=*/false, 2.0, 0.4);
  // Largest |error| 0.02 -> 0.4 rad/s: every joint at 0.4 / 0.02 = 20 times its error.
  const ArmQ expected{0.4, -0.2, 0.0, 0.1, 0.0, 0.0, -0.4};
  for (size_t j = 0; j < 7; ++j) EXPECT_NEAR(qd[j], expected[j], 1e-9) << j;
}

TEST(ResetVelocity, OnTheWaypointNothingMoves) {
  const ArmQ q{0.3, -0.2, 0.1, 0.0, 0.5, -0.5, 1.0};
  for (bool last : {true, false}) {
    const ArmQ qd = ResetVelocity(q, q.data(), last, 2.0, 0.4);
    for (size_t j = 0; j < 7; ++j) EXPECT_EQ(qd[j], 0.0) << j << (last ? " last" : " intermediate");
  }
}

}  // namespace
}  // namespace ddpgfd::actor
