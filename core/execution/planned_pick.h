#pragma once
// Whether a robot action planned against the scene still holds: its grasp is where the cube was when it was
// planned. A cube moved, placed or deleted under a dispatched action is a grasp of empty air (or of the
// wrong thing), so the action is withdrawn and planned again. The simulated cell's robot checks the same
// before it closes its gripper.

#include <optional>
#include <string>

#include "core/model/scene.h"

namespace tandem::execution {

// How far a cube may lie from where its grasp was planned and still be grasped, metres: the gripper's
// clearance around a cube.
inline constexpr double kGraspTolerance_m = 0.01;

// The cube a robot action picks, as the scene had it when the action was planned.
struct PlannedPick {
  std::string object_id;
  model::Vector3 position;
};

// Why `pick` no longer holds in `scene` (the cube is gone, no longer free, or more than kGraspTolerance_m
// from where it was), nullopt while it does. Once its robot has started the action, the cube is GRASPED
// by it (`grasped_by_it`): that state is the one that holds, and a move still does not.
std::optional<std::string> WhyPickNoLongerHolds(const model::Scene& scene, const PlannedPick& pick,
                                                bool grasped_by_it = false);

}  // namespace tandem::execution
