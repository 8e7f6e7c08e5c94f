#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/demo_set.h"

namespace ddpgfd::demos {

// Runs the task's scripted demonstrator until `count` episodes succeeded (as a
// person discards a failed demonstration), from seeds derived from `seed`;
// gives up after 3 * count attempts with a StartupError.
core::DemoSet RecordDemos(const std::string& task, int count, uint64_t seed);

// The episode of a joint trajectory (one point per control step) executed
// through the task's P-controller (sim::TrajectoryFollower) from `reset_seed`'s
// socket pose, the arm starting at the trajectory's first point. This is the
// path a trajectory recorded on the robot takes.
core::Episode EpisodeFromTrajectory(const std::string& task, const std::vector<std::array<double, 7>>& trajectory,
                                     uint64_t reset_seed);

}  // namespace ddpgfd::demos
