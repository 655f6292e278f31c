#pragma once
// A planned action (the action planner's movements with their time-parametrized trajectories) as a
// playback, as the cell's robot would execute it.

#include <vector>

#include "absl/status/statusor.h"
#include "core/action/action_planner.h"
#include "core/cell/trajectory_playback.h"

namespace tandem::cell {

// From the robot at `start` (the plan's start configuration). A movement without samples (a gripper
// command) holds the robot where it is for its duration. TrajectoryPlayback::Create's errors.
absl::StatusOr<TrajectoryPlayback> PlaybackOf(const action::ActionPlan& plan, const std::vector<double>& start);

}  // namespace tandem::cell
