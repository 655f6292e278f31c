#pragma once
// The action planner's movements as the API's Movement messages (PlanAction, an execution's dispatches),
// and back for a caller that plays them (the robot's driver).

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/action/action_planner.h"
#include "tandem/v1/planner.pb.h"

namespace tandem::convert {

v1::PathSource ToProto(action::PathSource source);
// UNSPECIFIED reads as PLANNED; INVALID_ARGUMENT naming the field for a value the API does not define.
absl::StatusOr<action::PathSource> FromProto(v1::PathSource source);

// `joint_names` in the robot model's order, as the movement's positions are.
v1::Movement ToProto(const action::PlannedMovement& movement, const std::vector<std::string>& joint_names);
// The movement with its goal and every trajectory sample in the order of `joint_names` (the robot model's),
// whatever order the message names its joints in; joints it names beyond those are left out. A movement
// without trajectory points (a gripper command) keeps its duration and no samples. INVALID_ARGUMENT naming
// the movement for a joint the goal or trajectory lacks, a point with too few positions, or velocities
// that are neither absent nor one per joint.
absl::StatusOr<action::PlannedMovement> FromProto(const v1::Movement& movement,
                                                  const std::vector<std::string>& joint_names);

}  // namespace tandem::convert
