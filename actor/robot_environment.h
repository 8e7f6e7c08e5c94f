#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/bus/bus.h"
#include "common/config/config_registry.h"
#include "common/process/heartbeat.h"
#include "msgs/robot_bus_endpoint.h"
#include "msgs/robot_bus_watch.h"
#include "sim/environment.h"
#include "sim/insertion_env.h"

namespace ddpgfd::actor {

// The `robot.*` keys of a robot actor (actor/README.md).
struct RobotEnvironmentConfig {
  std::string key_file;            // the robot bus's key file (`ddpgfd safety keys`)
  std::string scene = "twin";      // who answers scene resets: twin (the driver's) | operator (a person, `ddpgfd scene`)
  double reset_speed = 0.4;        // rad/s: largest joint speed of the reset motion (the gate caps it further)
  double reset_gain = 2.0;         // 1/s: the reset's joint P-controller, qd = gain (q* - q)
  double reset_tolerance = 0.01;   // rad: a reset waypoint is reached within this
  double lift_height = 0.06;       // m: the plug is lifted this far before the arm goes back
  double reset_timeout_s = 30.0;   // a reset motion that takes longer is logged and given up
  double scene_timeout_s = 10.0;   // twin: a scene reset unanswered this long is logged (and asked again)
  double start_timeout_s = 30.0;   // waiting for the gate and the driver at start
  double max_state_age_s = 0.05;   // a ROBOT_STATE older than this when acting aborts the episode
  // Not a key: the actor sets it from --reward (sim::EndOfEpisode). True: the
  // arm is held at the goal, which ends the episode; false (shaped): it acts on.
  bool hold_at_goal = true;

  void Validate() const;  // throws StartupError naming the robot.* key
};
void RegisterRobotEnvironmentConfig(ConfigRegistry& registry, RobotEnvironmentConfig& config);

// The reset motion's joint velocity at arm pose `q` towards `waypoint`: for
// the `last` waypoint a P-controller, gain (q* - q) capped at max_speed per
// joint (the arm comes to rest on it); for an intermediate one, full speed
// along the chord (the largest joint at max_speed, the rest in proportion),
// so the arm does not slow down at every waypoint it only passes through.
std::array<double, 7> ResetVelocity(const std::array<double, 7>& waypoint, const double* q, bool last, double gain,
                                    double max_speed);

// A task on the robot (sim::Environment, so the actor's episode loop is the
// same for sim and robot): the arm seen only through ROBOT_STATE, moved only
// through the safety gate (signed AGENT_COMMANDs at the task's control rate,
// InsertionEnv::kControlPeriod on absolute deadlines), the socket from
// SCENE_STATE. The observation and the rewards are sim/'s own code
// (InsertionEnv::SetMeasuredArm / SetSocketPose, then Observe and
// ComputeRewards on the arm model): one implementation, two sources of state.
//
// Reset: waits for a gate that is not in FAULT (an operator clears one) and
// a fresh state, lifts the plug straight up when it is in or at the socket,
// moves the tips along a straight line to the episode's start pose (the
// task's home pose plus its noise, from the seed) -- inverse-kinematics
// waypoints followed by a joint P-controller -- asks for a scene reset
// (SCENE_RESET; the twin re-places its socket, a real cell's operator
// re-places the real one) and waits for the answer. While it waits it sends
// zero velocities, so the gate holds the arm at rest.
// Step: one command, one control period, the newest state. An episode ends
// after kMaxSteps (5 s), or at success under the sparse reward (the arm is
// then held; hold_at_goal); one the gate
// faults or restarts in, or whose state goes stale, is aborted (not data).
class RobotEnvironment final : public sim::Environment {
 public:
  // `heartbeat` (may be null) is beaten in every wait: for the gate, an
  // operator, a scene reset.
  RobotEnvironment(bus::Bus& bus, const std::string& task, int32_t actor_id, RobotEnvironmentConfig config,
                   Heartbeat* heartbeat = nullptr);
  ~RobotEnvironment() override;  // sends a last zero command

  std::string name() const override { return env_.name(); }
  int obs_dim() const override { return env_.obs_dim(); }
  int act_dim() const override { return env_.act_dim(); }
  int max_steps() const override { return env_.max_steps(); }
  std::vector<float> Reset(uint64_t seed) override;
  sim::StepResult Step(const std::vector<float>& action) override;
  void SetPolicyVersion(int64_t version) override { policy_version_ = version; }
  void Interrupt() override { interrupted_.store(true); }

  // Counters for the log and the tests.
  int64_t commands_sent() const { return commands_sent_; }
  int64_t aborted_episodes() const { return aborted_; }
  int64_t scene_resets() const { return scene_resets_; }

 private:
  using Clock = std::chrono::steady_clock;
  // Every loop of the robot path asks this on each pass: it beats the heartbeat too.
  bool interrupted() const {
    if (heartbeat_ != nullptr) heartbeat_->Beat();
    return interrupted_.load();
  }
  void Send(const std::array<double, 7>& qd);
  void Hold() { Send({}); }
  // Waits (holding the arm) for a gate out of FAULT and a fresh state; adopts the gate's session.
  bool WaitForGate();
  // A fresh state, or none (stale or missing).
  std::optional<ddpgfd_msgs::robot_state_t> FreshState() const;
  // Drives the arm through `waypoints` with the joint P-controller; false when interrupted, faulted or timed out.
  bool DriveThrough(const std::vector<std::array<double, 7>>& waypoints);
  // The reset's path from `state` to the joint pose `start` (its last waypoint).
  std::vector<std::array<double, 7>> ResetWaypoints(const ddpgfd_msgs::robot_state_t& state,
                                                    const std::array<double, 7>& start);
  bool ResetScene(uint64_t seed);
  // Held at a face of the gate's box: a motion the gate lets through, away from it.
  void LeaveBoxFace(const ddpgfd_msgs::robot_state_t& state, const std::array<double, 7>& start);
  std::vector<float> Observe(const ddpgfd_msgs::robot_state_t& state);
  std::string GateProblem() const;  // "" while the gate is usable

  RobotEnvironmentConfig config_;
  int32_t actor_id_;
  sim::InsertionEnv env_;   // the arm model: kinematics, observation, rewards
  sim::DataPtr scratch_;    // inverse kinematics of the lift
  std::vector<int> tips_;
  msgs::RobotBusWatch watch_;
  bus::Publisher<ddpgfd_msgs::agent_command_t> command_pub_;
  bus::Publisher<ddpgfd_msgs::scene_reset_t> reset_pub_;
  msgs::SignedSender<ddpgfd_msgs::agent_command_t> command_sender_;
  msgs::SignedSender<ddpgfd_msgs::scene_reset_t> reset_sender_;
  std::atomic<bool> interrupted_{false};
  Heartbeat* heartbeat_;
  int64_t policy_version_ = -1;
  int64_t gate_session_ = 0;
  int64_t reset_id_ = 0;
  int steps_ = 0;
  Clock::time_point next_tick_;
  int64_t commands_sent_ = 0, aborted_ = 0, scene_resets_ = 0;
};

}  // namespace ddpgfd::actor
