#pragma once
// The action planner's movements as the API's Movement messages (PlanAction, an execution's dispatches).

#include <string>
#include <vector>

#include "core/action/action_planner.h"
#include "tandem/v1/planner.pb.h"

namespace tandem::server {

v1::PathSource ToProto(action::PathSource source);
// `joint_names` in the robot model's order, as the movement's positions are.
v1::Movement ToProto(const action::PlannedMovement& movement, const std::vector<std::string>& joint_names);

}  // namespace tandem::server
