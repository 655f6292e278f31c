#pragma once
// A robot configuration of the scene (named joints in any order, or positions alone in the model's order)
// as a joint vector of the robot model; every joint needs a finite position within its limits.

#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/scene.h"
#include "core/robot/robot_model.h"

namespace tandem::robot {

// INVALID_ARGUMENT naming `field` and the joint or value that is wrong.
absl::StatusOr<std::vector<double>> JointVector(const RobotModel& robot, const model::RobotConfiguration& configuration,
                                                std::string_view field);

}  // namespace tandem::robot
