#pragma once
// The path an action's tool centre point follows, for people to see where the robot goes next (a console
// draws it over the cell): each movement's trajectory through forward kinematics, in the cell frame.

#include <Eigen/Geometry>

#include <cstddef>
#include <vector>

#include "core/action/action_planner.h"
#include "core/robot/kinematics.h"

namespace tandem::action {

struct ToolPathOptions {
  double spacing_m = 0.02;      // a point is kept once the tool has moved this far from the last one kept
  std::size_t max_points = 256;  // at most this many: the spacing grows for a longer path
};

// The tool's positions along `plan`'s movements, from the first trajectory sample to the last, `base` the
// robot's mounting in the cell frame. Gripper commands add nothing (the tool stands still). Empty for a plan
// without trajectories.
std::vector<Eigen::Vector3d> ToolPath(const robot::Kinematics& kinematics, const Eigen::Isometry3d& base,
                                      const ActionPlan& plan, const ToolPathOptions& options = {});

}  // namespace tandem::action
