#pragma once

#include <string>

#include "core/demo_set.h"

namespace ddpgfd::demos {

// What a conversion found, beside the demonstrations.
struct RobotLogSummary {
  int64_t events = 0, robot_states = 0, scene_states = 0, other_events = 0;
  int segments = 0;            // scenes (episodes offered)
  int successes = 0;           // converted (the goal was reached)
  int without_motion = 0;      // segments in which the arm never moved
  int without_success = 0;     // segments whose motion never reached the goal (discarded)
  int64_t clipped_actions = 0; // action components the P-controller clipped to [-1, 1] (moved faster than the agent can)
};

// The paper's demonstrations from recorded arm motion: an LCM log holding
// ROBOT_STATE (lcm-logger of an arm moved by hand in gravity compensation,
// or of a teleoperated or scripted session) and SCENE_STATE becomes a
// demonstration set of agent-space transitions.
//
// Episodes: a new SCENE_STATE answer (another reset_id, or the first scene)
// starts a segment; its states, from the first one in which the arm moves
// (a joint faster than 0.02 rad/s), are sampled at the task's control period
// (nearest recorded state) for at most kMaxSteps steps. Each step's
// observation is built from the recorded state and the segment's socket
// pose by sim/'s own observation code (InsertionEnv::SetMeasuredArm), the
// action by the joint P-controller of sim::TrajectoryFollower towards the
// next sampled joint positions, the rewards at the next state by sim/'s
// reward code. A segment ends at the first state that reaches the goal (it
// becomes a demonstration); one that never does is discarded, as a person
// discards a failed demonstration.
//
// Throws StartupError naming the file for what makes it unusable: missing,
// truncated, corrupt (LcmEventLogReader), a ROBOT_STATE or SCENE_STATE that
// does not decode, no ROBOT_STATE or no SCENE_STATE at all (a foreign log),
// or no segment that reaches the goal.
core::DemoSet DemosFromRobotLog(const std::string& path, const std::string& task, RobotLogSummary* summary = nullptr);

}  // namespace ddpgfd::demos
