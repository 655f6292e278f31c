// A robot action's grasp holds while its cube is where the action was planned on: free and within the
// gripper's tolerance; moved, placed or gone, the action no longer holds, and why is named.

#include "core/execution/planned_pick.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tandem::execution {
namespace {

using ::testing::HasSubstr;

model::Scene SceneWithCube(double x, model::ObjectState state = model::ObjectState::kFree) {
  model::Object cube;
  cube.id = "cube-blue-01";
  cube.kind = model::ObjectKind::kCube;
  cube.pose.position = {x, 0.5, 0.775};
  cube.state = state;
  if (state == model::ObjectState::kPlaced) cube.slot_label = "A1";
  model::Scene scene;
  scene.objects = {cube};
  return scene;
}

TEST(PlannedPick, HoldsWhileTheCubeIsWhereItWas) {
  const PlannedPick pick{"cube-blue-01", {0.30, 0.5, 0.775}};
  EXPECT_FALSE(WhyPickNoLongerHolds(SceneWithCube(0.30), pick).has_value());
  EXPECT_FALSE(WhyPickNoLongerHolds(SceneWithCube(0.305), pick).has_value()) << "within the tolerance";
}

TEST(PlannedPick, AMovedPlacedOrDeletedCubeIsNamed) {
  const PlannedPick pick{"cube-blue-01", {0.30, 0.5, 0.775}};
  EXPECT_THAT(WhyPickNoLongerHolds(SceneWithCube(0.37), pick).value_or(""), HasSubstr("moved 70 mm"));
  EXPECT_THAT(WhyPickNoLongerHolds(SceneWithCube(0.30, model::ObjectState::kPlaced), pick).value_or(""),
              HasSubstr("is placed in slot A1"));
  EXPECT_THAT(WhyPickNoLongerHolds(model::Scene{}, pick).value_or(""), HasSubstr("is gone"));
}

TEST(PlannedPick, ACubeGraspedByItsOwnActionHoldsAndAnotherGraspDoesNot) {
  const PlannedPick pick{"cube-blue-01", {0.30, 0.5, 0.775}};
  EXPECT_FALSE(WhyPickNoLongerHolds(SceneWithCube(0.30, model::ObjectState::kGrasped), pick, true).has_value());
  EXPECT_THAT(WhyPickNoLongerHolds(SceneWithCube(0.37, model::ObjectState::kGrasped), pick, true).value_or(""),
              HasSubstr("moved 70 mm"));
  // Grasped by someone else (a person took it): the robot's action no longer holds.
  EXPECT_THAT(WhyPickNoLongerHolds(SceneWithCube(0.30, model::ObjectState::kGrasped), pick).value_or(""),
              HasSubstr("is grasped"));
  // Its own action started, but the cube is free again: someone took it from the gripper and put it down.
  EXPECT_THAT(WhyPickNoLongerHolds(SceneWithCube(0.30), pick, true).value_or(""), HasSubstr("is free"));
}

}  // namespace
}  // namespace tandem::execution
