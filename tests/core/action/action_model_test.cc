#include "core/action/action_model.h"

#include <gtest/gtest.h>

namespace tandem::action {
namespace {

TEST(PickAndPlaceTest, NineMovementsInOrderWithAttachment) {
  const ActionModel model = PickAndPlace({.approach_offset_m = 0.12, .gripper_open_s = 0.4, .gripper_close_s = 0.6});
  ASSERT_EQ(model.movements.size(), 9u);
  const std::vector<std::string> names = {"pre_pick",  "open_gripper", "pick",         "close_gripper", "post_grasp",
                                          "pre_place", "place",        "open_gripper", "post_place"};
  const std::vector<bool> attached = {false, false, false, true, true, true, true, false, false};
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(model.movements[i].name, names[i]) << i;
    EXPECT_EQ(model.movements[i].object_attached, attached[i]) << names[i];
  }
  EXPECT_DOUBLE_EQ(model.approach_offset_m, 0.12);
  const std::vector<TargetKind> targets = {TargetKind::kPrePick, TargetKind::kPick, TargetKind::kPostGrasp,
                                           TargetKind::kPrePlace, TargetKind::kPlace, TargetKind::kPostPlace};
  std::vector<TargetKind> seen;
  for (const Movement& m : model.movements) {
    if (m.kind == MovementKind::kMove) {
      seen.push_back(m.target);
      EXPECT_EQ(ToString(m.target), m.name);
    }
  }
  EXPECT_EQ(seen, targets);
  EXPECT_EQ(model.movements[1].gripper, GripperCommand::kOpen);
  EXPECT_DOUBLE_EQ(model.movements[1].duration_s, 0.4);
  EXPECT_EQ(model.movements[3].gripper, GripperCommand::kClose);
  EXPECT_DOUBLE_EQ(model.movements[3].duration_s, 0.6);
  EXPECT_EQ(model.movements[7].kind, MovementKind::kGripper);
  EXPECT_EQ(model.movements[7].gripper, GripperCommand::kOpen);
}

TEST(PickAndPlaceTest, WithoutTheRetreatTheEightMovementsOfTheDesign) {
  const ActionModel model = PickAndPlace({.retreat_after_place = false});
  ASSERT_EQ(model.movements.size(), 8u);
  EXPECT_EQ(model.movements.back().name, "open_gripper");
}

TEST(PickAndPlaceTest, Defaults) {
  const ActionModel model = PickAndPlace();
  EXPECT_DOUBLE_EQ(model.approach_offset_m, 0.07);
  EXPECT_DOUBLE_EQ(model.movements[1].duration_s, 0.5);
  EXPECT_DOUBLE_EQ(model.movements[3].duration_s, 0.5);
}

}  // namespace
}  // namespace tandem::action
