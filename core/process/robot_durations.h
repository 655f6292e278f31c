#pragma once
// The robot's pick-and-place duration from its motion, for the process model: the robot moves in straight
// joint-space lines at its joint speed limits (each segment takes as long as its slowest joint needs)
// between its home configuration, the approach poses above the cube and the slot and back, plus linear
// approach/retreat moves and gripper times. The configurations come from IK (the nearest solution to the
// previous one). An unreachable cube or slot gives an infinite duration.

#include <memory>

#include "core/model/scene.h"
#include "core/process/mosaic_model.h"
#include "core/robot/inverse_kinematics.h"

namespace tandem::process {

struct RobotMotionTiming {
  double gripper_s = 0.5;         // each open or close
  // Height of the approach pose above the grasp. The action planner approaches from 6 cm
  // (action::PickAndPlaceOptions); this estimate keeps 10 cm, the height its task-planning figures were
  // measured with, and so overestimates a pick-and-place by about 0.6 s (16 cm more of approach and
  // retreat at approach_speed).
  double approach_m = 0.10;
  double approach_speed = 0.25;   // m/s of the straight approach and retreat
  double track_resolution_m = 0.05;
};

// The duration estimate for `scene` (its robot base and stored configuration as the home configuration).
PickPlaceDuration RobotJointMotionDuration(const std::shared_ptr<const robot::InverseKinematics>& ik,
                                           const model::Scene& scene, const RobotMotionTiming& timing = {});

}  // namespace tandem::process
