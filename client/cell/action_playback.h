#pragma once
// An action as PlanAction or a dispatch gives it (movements with joint trajectories) made a playback in the
// robot model's joint order.

#include <vector>

#include "absl/status/statusor.h"
#include "core/cell/trajectory_playback.h"
#include "core/robot/robot_model.h"
#include "tandem/v1/planner.pb.h"

namespace tandem::cell {

// From the robot at `start`. A movement without a trajectory (a gripper command) keeps the robot where it
// is for its duration. INVALID_ARGUMENT naming the movement for a joint the trajectory lacks or a short
// point.
absl::StatusOr<TrajectoryPlayback> PlaybackOf(const google::protobuf::RepeatedPtrField<v1::Movement>& action,
                                              const robot::RobotModel& robot, const std::vector<double>& start);

}  // namespace tandem::cell
