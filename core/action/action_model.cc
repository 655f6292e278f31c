#include "core/action/action_model.h"

#include "core/common/enum_names.h"

namespace tandem::action {
namespace {

Movement Move(std::string name, TargetKind target, bool attached) {
  Movement movement;
  movement.name = std::move(name);
  movement.target = target;
  movement.object_attached = attached;
  return movement;
}

Movement Gripper(GripperCommand command, double duration_s, bool attached) {
  Movement movement;
  movement.name = command == GripperCommand::kOpen ? "open_gripper" : "close_gripper";
  movement.kind = MovementKind::kGripper;
  movement.gripper = command;
  movement.duration_s = duration_s;
  movement.object_attached = attached;
  return movement;
}

}  // namespace

std::string_view ToString(TargetKind target) {
  static constexpr std::array<std::string_view, 6> kNames = {"pre_pick", "pick", "post_grasp", "pre_place", "place",
                                                             "post_place"};
  return EnumName(target, kNames);
}

std::string_view ToString(GripperCommand command) {
  static constexpr std::array<std::string_view, 2> kNames = {"open", "close"};
  return EnumName(command, kNames);
}

ActionModel PickAndPlace(const PickAndPlaceOptions& options) {
  ActionModel model;
  model.name = "pick_and_place";
  model.approach_offset_m = options.approach_offset_m;
  model.movements = {
      Move("pre_pick", TargetKind::kPrePick, false),
      Gripper(GripperCommand::kOpen, options.gripper_open_s, false),
      Move("pick", TargetKind::kPick, false),
      // Attached from the close on: the object is held as soon as the fingers shut.
      Gripper(GripperCommand::kClose, options.gripper_close_s, true),
      Move("post_grasp", TargetKind::kPostGrasp, true),
      Move("pre_place", TargetKind::kPrePlace, true),
      Move("place", TargetKind::kPlace, true),
      Gripper(GripperCommand::kOpen, options.gripper_open_s, false),
  };
  if (options.retreat_after_place) model.movements.push_back(Move("post_place", TargetKind::kPostPlace, false));
  return model;
}

}  // namespace tandem::action
