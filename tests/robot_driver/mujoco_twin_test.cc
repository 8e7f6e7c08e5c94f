// The MuJoCo twin backend, in-process with an injected clock: it keeps
// 1000 physics steps per wall second, reports external wrenches (a push on
// the plug, a contact with the table) through tau_ext and f_ext, catches up
// a short stall at most max_catchup_steps per tick and re-syncs after a long one.
#include "robot_driver/mujoco_twin.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "common/error.h"

namespace ddpgfd::robot_driver {
namespace {

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kT0 = 5'000 * kMs;  // an arbitrary monotonic start

double Norm3(const Wrench& w, size_t first) {
  return std::sqrt(w[first] * w[first] + w[first + 1] * w[first + 1] + w[first + 2] * w[first + 2]);
}

double Norm(const JointArray& a) {
  double s = 0;
  for (const double x : a) s += x * x;
  return std::sqrt(s);
}

class TwinTest : public ::testing::Test {
 protected:
  void Open(const TwinConfig& config) {
    twin_ = std::make_unique<MujocoTwin>(config);
    twin_->Open();
    ASSERT_TRUE(twin_->Read(now_, &reading_));  // starts the twin's clock
  }
  // `n` ticks of 1 ms; returns the largest number of physics steps one took.
  int64_t Ticks(int n) {
    int64_t most = 0;
    for (int i = 0; i < n; ++i) {
      now_ += kMs;
      most = std::max(most, TickAt(now_));
    }
    return most;
  }
  int64_t TickAt(int64_t t) {
    const int64_t before = twin_->counters().steps.load();
    EXPECT_TRUE(twin_->Read(t, &reading_));
    return twin_->counters().steps.load() - before;
  }

  std::unique_ptr<MujocoTwin> twin_;
  RobotReading reading_;
  int64_t now_ = kT0;
};

TEST_F(TwinTest, StepsOneMillisecondPerTickAndStaysAtRest) {
  Open(TwinConfig{});
  const JointArray home = reading_.q;
  const sim::InsertionTaskSpec& peg = sim::GetInsertionTask("peg");
  for (size_t j = 0; j < kJoints; ++j) EXPECT_NEAR(home[j], peg.home_q[j], 0.1) << j;  // home plus 0.02 rad noise
  EXPECT_EQ(Ticks(1000), 1);
  EXPECT_EQ(twin_->counters().steps.load(), 1000);  // 1000 steps in one wall second
  EXPECT_NEAR(twin_->twin_time_s(), 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(twin_->env().model()->opt.timestep, 0.001);
  EXPECT_EQ(twin_->counters().catchup_steps.load(), 0);
  EXPECT_FALSE(reading_.fault);
  // Commanded zero, gravity compensated, nothing touching: at rest, no external force.
  EXPECT_LT(Norm(reading_.qd), 0.01);
  for (size_t j = 0; j < kJoints; ++j) EXPECT_NEAR(reading_.q[j], home[j], 0.005) << j;
  EXPECT_LT(Norm3(reading_.f_ext, 0), 1.0);
  EXPECT_LT(Norm3(reading_.f_ext, 3), 0.1);
  EXPECT_LT(Norm(reading_.tau_ext), 0.1);
}

TEST_F(TwinTest, JitteredTicksStillStepOncePerTick) {
  Open(TwinConfig{});
  int64_t most = 0, least = 100;
  for (int i = 1; i <= 200; ++i) {
    const int64_t jitter = (i % 3 == 0 ? 300 : -200) * 1000;  // +0.3 / -0.2 ms
    const int64_t steps = TickAt(kT0 + i * kMs + jitter);
    most = std::max(most, steps);
    least = std::min(least, steps);
  }
  EXPECT_EQ(most, 1);
  EXPECT_EQ(least, 1);
}

TEST_F(TwinTest, PushOnThePlugIsTheExternalWrench) {
  TwinConfig c;
  c.push_at_s = 0.2;
  c.push_duration_s = 0.3;
  c.push_force = {0.0, 40.0, 0.0};  // N, world: sideways, away from table and socket
  Open(c);
  Ticks(250);  // 50 ms into the push
  ASSERT_GT(twin_->twin_time_s(), 0.2);
  const double force = Norm3(reading_.f_ext, 0);
  EXPECT_NEAR(force, 40.0, 4.0);  // within 10%
  EXPECT_NEAR(reading_.f_ext[1], 40.0, 4.0);
  EXPECT_GT(Norm(reading_.tau_ext), 1.0);
  // Moved to the flange: the torque is r x F, r from the flange to the plug's
  // centre of mass (where xfrc_applied acts).
  const mjData* d = twin_->env().data();
  const int flange = mj_name2id(twin_->env().model(), mjOBJ_BODY, "flange");
  const int plug = twin_->env().plug_body();
  Eigen::Vector3d r, f(0.0, 40.0, 0.0);
  for (int i = 0; i < 3; ++i) r(i) = d->xipos[3 * plug + i] - d->xpos[3 * flange + i];
  const Eigen::Vector3d torque = r.cross(f);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(reading_.f_ext[static_cast<size_t>(3 + i)], torque(i), 0.05) << i;
  std::printf("push 40 N: f_ext force %.3f N (%.3f %.3f %.3f), torque (%.4f %.4f %.4f) N m, |tau_ext| %.3f N m\n",
              force, reading_.f_ext[0], reading_.f_ext[1], reading_.f_ext[2], reading_.f_ext[3], reading_.f_ext[4],
              reading_.f_ext[5], Norm(reading_.tau_ext));
  // After the push: nothing again.
  Ticks(300);
  EXPECT_LT(Norm3(reading_.f_ext, 0), 1.0);
}

// The contact path: the flange driven straight down onto the table (the
// plug's tip touches first); f_ext then matches the contact forces summed
// over the plug, and points up.
TEST_F(TwinTest, TableContactShowsInFExt) {
  Open(TwinConfig{});
  const mjModel* m = twin_->env().model();
  const mjData* d = twin_->env().data();
  const int flange = mj_name2id(m, mjOBJ_BODY, "flange");
  const int plug = twin_->env().plug_body();
  std::vector<double> jacp(static_cast<size_t>(3 * m->nv)), jacr(static_cast<size_t>(3 * m->nv));
  auto velocity_for = [&](double vz) {
    // Joint velocities moving the flange at (0, 0, vz) m/s without turning it.
    mj_jacBody(m, d, jacp.data(), jacr.data(), flange);
    Eigen::Matrix<double, 6, 7> jac;
    for (int r = 0; r < 3; ++r) {
      for (int j = 0; j < 7; ++j) {
        jac(r, j) = jacp[static_cast<size_t>(r * m->nv + j)];
        jac(r + 3, j) = jacr[static_cast<size_t>(r * m->nv + j)];
      }
    }
    Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Zero();
    twist(2) = vz;
    const Eigen::Matrix<double, 7, 1> qd = jac.transpose() * (jac * jac.transpose()).ldlt().solve(twist);
    JointArray out{};
    for (int j = 0; j < 7; ++j) out[static_cast<size_t>(j)] = qd(j);
    return out;
  };
  // Down at 5 cm/s until the tip touches, then on at 5 mm/s for 0.2 s.
  int touched_at = -1;
  for (int t = 0; t < 6000; ++t) {
    twin_->Write(velocity_for(touched_at < 0 ? -0.05 : -0.005));
    Ticks(1);
    if (touched_at < 0 && d->ncon > 0) touched_at = t;
    if (touched_at >= 0 && t > touched_at + 200) break;
  }
  ASSERT_GE(touched_at, 0) << "never reached the table";
  // The contact forces on the plug, world frame (MuJoCo: the force geom1 exerts on geom2, in the contact frame).
  Eigen::Vector3d on_plug = Eigen::Vector3d::Zero();
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& con = d->contact[i];
    const bool plug1 = m->geom_bodyid[con.geom1] == plug, plug2 = m->geom_bodyid[con.geom2] == plug;
    if (!plug1 && !plug2) continue;
    mjtNum local[6];
    mj_contactForce(m, d, i, local);
    Eigen::Vector3d world = Eigen::Vector3d::Zero();
    for (int r = 0; r < 3; ++r) world += local[r] * Eigen::Vector3d(con.frame[3 * r], con.frame[3 * r + 1], con.frame[3 * r + 2]);
    on_plug += plug2 ? world : Eigen::Vector3d(-world);
  }
  std::printf("table contact after %d ms: %d contacts, on the plug (%.2f %.2f %.2f) N, f_ext (%.2f %.2f %.2f) N\n",
              touched_at, d->ncon, on_plug(0), on_plug(1), on_plug(2), reading_.f_ext[0], reading_.f_ext[1],
              reading_.f_ext[2]);
  EXPECT_GT(reading_.f_ext[2], 1.0);  // the table pushes up
  EXPECT_GT(Norm(reading_.tau_ext), 0.1);
  EXPECT_NEAR(reading_.f_ext[2], on_plug(2), 0.1 * std::abs(on_plug(2)) + 0.5);
  EXPECT_NEAR(reading_.f_ext[0], on_plug(0), 0.1 * std::abs(on_plug(2)) + 0.5);
  EXPECT_NEAR(reading_.f_ext[1], on_plug(1), 0.1 * std::abs(on_plug(2)) + 0.5);
}

TEST_F(TwinTest, ShortStallCatchesUpAtMostMaxCatchupStepsPerTick) {
  TwinConfig c;
  c.max_catchup_steps = 3;
  Open(c);
  Ticks(100);
  // The loop stalls for 50 ms: the next tick owes 50 steps.
  now_ += 50 * kMs;
  EXPECT_EQ(TickAt(now_), 3);
  int64_t most = 0;
  int ticks_to_catch_up = 0;
  while (twin_->counters().steps.load() < (now_ - kT0) / kMs) {
    now_ += kMs;
    most = std::max(most, TickAt(now_));
    ++ticks_to_catch_up;
    ASSERT_LT(ticks_to_catch_up, 100);
  }
  EXPECT_EQ(most, 3);
  // 47 steps behind after the stall's tick, 2 regained per tick: 24 ticks.
  EXPECT_EQ(ticks_to_catch_up, 24);
  EXPECT_EQ(twin_->counters().resyncs.load(), 0);
  EXPECT_EQ(twin_->counters().catchup_steps.load(), 2 + 24 * 2 - 1);  // steps beyond one per tick
  EXPECT_EQ(Ticks(10), 1);  // and then one per tick again
  std::printf("50 ms stall: caught up in %d ticks, %lld catch-up steps\n", ticks_to_catch_up + 1,
              static_cast<long long>(twin_->counters().catchup_steps.load()));
}

TEST_F(TwinTest, LongStallResyncsAndIsCounted) {
  Open(TwinConfig{});
  Ticks(100);
  const double before = twin_->twin_time_s();
  now_ += 150 * kMs;  // > 100 ms behind
  EXPECT_EQ(TickAt(now_), 1);  // the backlog dropped: this tick's step only
  EXPECT_EQ(twin_->counters().resyncs.load(), 1);
  EXPECT_EQ(twin_->counters().dropped_steps.load(), 149);
  EXPECT_NEAR(twin_->twin_time_s() - before, 0.001, 1e-9);
  EXPECT_EQ(Ticks(20), 1);  // in step with the clock again
  EXPECT_EQ(twin_->counters().catchup_steps.load(), 0);
  EXPECT_EQ(twin_->counters().resyncs.load(), 1);
  // A stall just under the threshold is caught up instead.
  now_ += 100 * kMs;
  EXPECT_EQ(TickAt(now_), 3);
  EXPECT_EQ(twin_->counters().resyncs.load(), 1);
}

TEST_F(TwinTest, TracksCommandedVelocity) {
  Open(TwinConfig{});
  JointArray qd{};
  qd[0] = 0.2;  // the base joint, free to turn
  twin_->Write(qd);
  Ticks(300);
  EXPECT_NEAR(reading_.qd[0], 0.2, 0.01);
  EXPECT_GT(std::abs(reading_.tau[0]), 0.0);  // the servo's force
}

TEST_F(TwinTest, SceneResetReplacesTheSocketBetweenStepsAndKeepsTheArm) {
  TwinConfig config;
  config.seed = 4;
  Open(config);
  RobotBackend::ScenePose scene;
  ASSERT_TRUE(twin_->has_scene());
  ASSERT_TRUE(twin_->Scene(&scene));
  EXPECT_EQ(scene.reset_id, 0);  // the opening scene: Reset(4)'s socket
  sim::InsertionEnv reference(sim::GetInsertionTask("peg"));
  reference.Reset(4);
  EXPECT_DOUBLE_EQ(scene.socket_pos[0], reference.socket_pose().pos[0]);
  Ticks(50);
  const JointArray q = reading_.q;
  twin_->RequestSceneReset(7, 1234, 99);
  EXPECT_TRUE(twin_->Scene(&scene));
  EXPECT_EQ(scene.reset_id, 0);  // not before the loop's next tick
  Ticks(1);
  ASSERT_TRUE(twin_->Scene(&scene));
  EXPECT_EQ(scene.reset_id, 7);
  EXPECT_EQ(scene.requester_session_id, 1234);
  reference.PlaceSocket(99);
  for (size_t i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(scene.socket_pos[i], reference.socket_pose().pos[i]) << i;
  for (size_t i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(twin_->env().socket_pose().pos[i], scene.socket_pos[i]) << i;
  for (size_t j = 0; j < kJoints; ++j) EXPECT_NEAR(reading_.q[j], q[j], 1e-3) << j;  // the arm did not jump
  EXPECT_EQ(twin_->counters().scene_resets.load(), 1);
  // The same request again (an actor asking until it hears the answer): answered, not re-placed.
  twin_->RequestSceneReset(7, 1234, 5);
  Ticks(1);
  ASSERT_TRUE(twin_->Scene(&scene));
  EXPECT_EQ(scene.reset_id, 7);
  EXPECT_DOUBLE_EQ(scene.socket_pos[0], reference.socket_pose().pos[0]);
  EXPECT_EQ(twin_->counters().scene_resets.load(), 1);
}

TEST(TwinConfigTest, BadValuesNameTheKey) {
  auto message = [](const TwinConfig& c) {
    try {
      c.Validate();
    } catch (const StartupError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  TwinConfig c;
  EXPECT_EQ(message(c), "");
  c.task = "nosuch";
  EXPECT_NE(message(c).find("twin.task"), std::string::npos);
  c = TwinConfig{};
  c.max_catchup_steps = 0;
  EXPECT_NE(message(c).find("twin.max_catchup_steps"), std::string::npos);
  c = TwinConfig{};
  c.push_force[2] = std::nan("");
  EXPECT_NE(message(c).find("twin.push_force"), std::string::npos);
}

}  // namespace
}  // namespace ddpgfd::robot_driver
