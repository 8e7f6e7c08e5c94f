#pragma once

#include <array>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "sim/environment.h"
#include "sim/insertion_task.h"
#include "sim/mujoco_model.h"

namespace ddpgfd::sim {

// One of the four insertion tasks in MuJoCo: the Sawyer-like arm
// (sim/models/sawyer.xml) with the task's plug on its flange and the socket
// on the table.
//
// Action (7): joint velocities in [-1, 1], times kActionScale rad/s, held by
// the joint-velocity servos for one control period (kPhysicsPerControl 2 ms
// physics steps; gravity and Coriolis forces are compensated on the arm's
// joints at every physics step, as the real arm does internally).
// Observation (35), in this order:
//   [0, 7)   joint positions q (rad)
//   [7, 14)  joint velocities q' (rad/s)
//   [14, 21) joint torques: the servos' actuator forces (N m)
//   [21, 24) socket position (m, world), [24, 28) socket orientation (quaternion w x y z)
//   [28, 31) plug position (m, world),   [31, 35) plug orientation (quaternion w x y z)
// Episode: kMaxSteps control steps (5 s). Rewards as the paper defines them
// (docs/SIMULATION.md): sparse +10 when sum_i W_g |g_i - x_i| < eps (the goal:
// `terminated`); shaped in [0, 1], computed every step either way. Whether the
// goal ends the episode depends on the reward that trains (EndOfEpisode).
class InsertionEnv final : public Environment {
 public:
  static constexpr double kControlPeriod = 1.0 / 6.0;  // s: the agent acts at 6 Hz
  static constexpr int kMaxSteps = 30;                  // 5 s
  static constexpr double kActionScale = 0.3;           // rad/s per unit action
  static constexpr int kObsDim = 35;
  static constexpr int kArmDofs = 7;

  explicit InsertionEnv(const InsertionTaskSpec& spec, const std::string& models_dir = ModelsDir());

  std::string name() const override { return spec_.name; }
  int obs_dim() const override { return kObsDim; }
  int act_dim() const override { return kArmDofs; }
  int max_steps() const override { return kMaxSteps; }
  std::vector<float> Reset(uint64_t seed) override;
  // Reset without building the observation: no allocation (the robot
  // driver's twin resets inside its real-time loop after a physics fault).
  void ResetScene(uint64_t seed);
  StepResult Step(const std::vector<float>& action) override;

  // Rewards of the current state.
  struct Rewards {
    double goal_distance = 0;  // sum_i W_g |g_i - x_i|
    double sparse = 0;
    double shaped = 0;
    bool success = false;
  };
  Rewards ComputeRewards() const;
  // Where the plug is against where it should be: the mean over the task's
  // sites of tip_i - goal_i in the socket's frame (m; z along the insertion
  // axis, > 0 above the goal). What tells a stuck policy's resting place
  // (`ddpgfd eval --episodes-csv`): on the socket's top, off to one side.
  std::array<double, 3> TipOffsetFromGoal() const;
  // The grasped part's own joints (the clip's prong hinges, the cable's ball
  // joints between the flange and the plug; none on a rigid plug), in the model's order, and where each is now: a
  // hinge's angle (rad), a slide's travel (m), a ball joint's rotation angle
  // from its reference (rad). What the observation does not report and a
  // stuck clip is decided by (`ddpgfd eval --trace`).
  const std::vector<std::string>& plug_joint_names() const { return plug_joint_names_; }
  std::vector<double> PlugJointPositions() const;

  const InsertionTaskSpec& spec() const { return spec_; }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  mjData* mutable_data() { return data_.get(); }
  int physics_per_control() const { return physics_per_control_; }
  // Puts the arm at rest at `q` (after Reset; the socket stays) and returns the observation.
  std::vector<float> SetArmPose(const std::array<double, kArmDofs>& q);
  // Runs one control step's physics with `ctrl` (rad/s per joint) directly.
  void StepPhysics(const std::array<double, kArmDofs>& joint_velocity);
  // One physics step (model timestep) with the servos at `joint_velocity`
  // and the arm gravity-compensated: StepPhysics is physics_per_control() of
  // these. No allocation (MuJoCo works on mjData's own stack), so the robot
  // driver's twin steps it inside its 1 kHz loop.
  void StepPhysicsOnce(const std::array<double, kArmDofs>& joint_velocity);
  // Sets the physics timestep (s; the model's is 2 ms) and with it
  // physics_per_control(). The robot driver's twin runs at 1 ms, one step per tick.
  void SetPhysicsTimestep(double seconds);
  // Called after every physics step of StepPhysics (so of Step): a
  // renderer's frames at the physics rate (ddpgfd render). Empty: none.
  void SetPhysicsObserver(std::function<void()> observer) { physics_observer_ = std::move(observer); }
  int plug_body() const { return plug_body_; }
  std::vector<float> Observe() const;

  // The socket's pose in the world (the scene a robot actor is told about).
  struct SocketPose {
    std::array<double, 3> pos{};
    std::array<double, 4> quat{1, 0, 0, 0};  // w x y z
  };
  SocketPose socket_pose() const;
  // Re-places only the socket, drawn from `seed` as Reset draws it (the arm
  // stays): the twin's scene reset. No allocation.
  void PlaceSocket(uint64_t seed);
  void SetSocketPose(const SocketPose& pose);

  // The second source of state (a robot actor): the arm as measured -- joint
  // positions, velocities and torques -- placed into this model by forward
  // kinematics (the plug where the grasp holds it, its own joints at rest).
  // Observe() and ComputeRewards() then describe the measured arm in the
  // scene set by SetSocketPose: the same code as the simulated source, with
  // the measured torques in place of the servos' forces. The next
  // Reset/Step returns to simulated state.
  struct MeasuredArm {
    std::array<double, kArmDofs> q{}, qd{}, tau{};
  };
  void SetMeasuredArm(const MeasuredArm& arm);

 private:
  InsertionTaskSpec spec_;
  ModelPtr model_;
  DataPtr data_;
  int physics_per_control_ = 0;
  int steps_ = 0;
  int socket_body_ = -1, plug_body_ = -1;
  std::vector<int> tips_, goals_, openings_;
  std::vector<int> plug_joints_;  // past the arm's, not the socket's, not free
  std::vector<std::string> plug_joint_names_;
  std::array<double, 3> socket_pos0_{};
  std::array<double, 4> socket_quat0_{};
  bool measured_ = false;  // Observe reports measured_tau_ (SetMeasuredArm)
  std::array<double, kArmDofs> measured_tau_{};
  std::function<void()> physics_observer_;
  void PlaceSocket(std::mt19937_64& rng);
};

}  // namespace ddpgfd::sim
