#pragma once
// Robot actions as data: the ordered movements of an action (the pick-and-place of DESIGN.md, "Action
// level"), so that goal generation and the action planner walk one list instead of hard-coding the steps.

#include <string>
#include <string_view>
#include <vector>

namespace tandem::action {

// What a movement does: move the arm to a pose, or work the gripper in place.
enum class MovementKind { kMove, kGripper };

// Where a kMove movement ends, relative to the object and the slot of the action.
enum class TargetKind {
  kPrePick,    // the approach pose above the object's grasp
  kPick,       // the grasp pose
  kPostGrasp,  // the retreat pose above the grasp, the object held
  kPrePlace,   // the approach pose above the slot's place pose, the object held
  kPlace,      // the place pose: the object's centre at the slot's pose
  kPostPlace,  // the retreat pose above the place pose, the object left in the slot
};

enum class GripperCommand { kOpen, kClose };

// The stable lower-case names ("pre_pick", "open").
std::string_view ToString(TargetKind target);
std::string_view ToString(GripperCommand command);

// One step of an action. `target` is meaningful for kMove, `gripper` and `duration_s` for kGripper.
struct Movement {
  std::string name;  // e.g. "pre_pick", "open_gripper"
  MovementKind kind = MovementKind::kMove;
  TargetKind target = TargetKind::kPrePick;
  GripperCommand gripper = GripperCommand::kOpen;
  double duration_s = 0.0;
  // True while the grasped object hangs from the tcp: collision checks then carry it along.
  bool object_attached = false;
};

// An action: its movements in execution order and the geometry its approach poses share.
struct ActionModel {
  std::string name;
  std::vector<Movement> movements;
  double approach_offset_m = 0.07;  // height of the approach and retreat poses above their grasp pose
};

struct PickAndPlaceOptions {
  // Along the vertical, above the grasp and the place pose. 7 cm keeps the fingertips (and a carried
  // cube) 2 cm above the neighbouring cubes at the approach pose, where the transfer movements end and
  // the default safety margin of 1 cm (checked 1.5 cm, see ActionPlanningOptions::safety) holds. The approach
  // is a straight line in joint space, so the tool bows off the vertical. With 10 cm the bow exceeded the
  // fingers' 2.5 mm clearance to the neighbours of a filled slot: in Experiment 2, 3 of ~75 place movements
  // then took 5-8 rad detours.
  double approach_offset_m = 0.07;
  double gripper_open_s = 0.5;
  double gripper_close_s = 0.5;
  // Lift the open gripper back to the approach height after the place (post_place). Without it the
  // action ends with the fingers around the cube just placed, 2.5 mm from its neighbours. The next action
  // would then have to start by threading out of that slot, a narrow passage RRT* finds only by luck:
  // single-goal timed out on 6-7 of the 25 tasks of Experiment 2 so. DESIGN.md's eight movements are the
  // pick-and-place without it.
  bool retreat_after_place = true;
};

// The movements of a pick-and-place: pre_pick, open_gripper, pick, close_gripper, post_grasp, pre_place,
// place, open_gripper and, with retreat_after_place, post_place. The object counts as attached from
// close_gripper up to the final open.
ActionModel PickAndPlace(const PickAndPlaceOptions& options = {});

}  // namespace tandem::action
