#pragma once

#include <random>

#include "sim/environment.h"
#include "sim/insertion_task.h"
#include "sim/mujoco_model.h"
#include "sim/trajectory_follower.h"

namespace ddpgfd::sim {

// The scripted demonstrator of the insertion tasks. At the first step of an
// episode it reads the socket pose from the observation and plans, with
// inverse kinematics on its own copy of the model, a joint trajectory that
// moves the plug's tip sites along straight lines through three phases:
// approach (above the opening), align (at the opening), insert (to the goal,
// pressing slightly past it). Human-like imperfection, drawn per episode
// within the task's DemoStyle: speed varies (by default +-20%), the path
// wobbles (a small lateral sine that fades at the opening), one episode in
// four first overshoots the approach point and corrects; a poor style (drive)
// also stops on the way and arrives above the opening off its axis, then
// corrects. The trajectory becomes actions through TrajectoryFollower,
// the same P-controller a recorded robot trajectory goes through.
class InsertionDemonstrator final : public Demonstrator {
 public:
  explicit InsertionDemonstrator(const InsertionTaskSpec& spec, const std::string& models_dir = ModelsDir());

  void Reset(uint64_t seed) override;
  std::vector<float> Act(const std::vector<float>& obs) override;

  // The planned joint trajectory of this episode (after the first Act).
  const std::vector<ArmQ>& plan() const { return follower_.reference(); }

 private:
  std::vector<ArmQ> Plan(const std::vector<float>& obs);

  InsertionTaskSpec spec_;
  ModelPtr model_;
  DataPtr data_;
  int socket_body_ = -1;
  std::vector<int> tips_, goals_, openings_;
  std::mt19937_64 rng_;
  bool planned_ = false;
  TrajectoryFollower follower_;
};

}  // namespace ddpgfd::sim
