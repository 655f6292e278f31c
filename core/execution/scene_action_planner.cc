#include "core/execution/scene_action_planner.h"

#include "core/action/human_posture.h"
#include "core/common/str_cat.h"
#include "core/process/mosaic_model.h"
#include "core/robot/joint_vector.h"

namespace tandem::execution {

SceneActionPlanner::SceneActionPlanner(SceneSource scene, WorldSource world, const robot::InverseKinematics& ik,
                                       action::ActionPlanningOptions options)
    : scene_(std::move(scene)), world_(std::move(world)), ik_(ik), options_(std::move(options)) {
  // Every object, grasp and track sample, each arm posture at its turn copy nearest to the start: all
  // copies would be ~30x more goals, most of them far away.
  options_.goals.turn_copies = robot::TurnCopies::kNearest;
}

absl::StatusOr<action::ActionPlan> SceneActionPlanner::Plan(const RobotActionRequest& request) {
  const std::optional<std::string> slot_label = process::SlotOfMosaicTask(request.task_id);
  if (!slot_label) {
    return absl::InvalidArgumentError(StrCat("task ", request.task_id, " is not a mosaic pick-and-place (PickPlace_<slot>)"));
  }
  absl::StatusOr<model::Scene> scene = scene_();
  if (!scene.ok()) return scene.status();
  const model::Slot* slot = model::FindSlot(*scene, *slot_label);
  if (slot == nullptr) return absl::NotFoundError(StrCat("task ", request.task_id, ": slot ", *slot_label, " is not in the scene"));
  absl::StatusOr<std::shared_ptr<const collision::CollisionWorld>> world = world_(*scene);
  if (!world.ok()) return world.status();

  action::HumanPresence presence;
  for (const std::string& human_task : request.concurrent_human_tasks) {
    if (auto reached = process::SlotOfMosaicTask(human_task)) {
      presence.reach_slot_label = *reached;
      break;
    }
  }
  absl::StatusOr<std::vector<double>> start = robot::JointVector((*world)->robot(), scene->robot, "stored robot configuration");
  if (!start.ok()) return start.status();
  absl::StatusOr<std::vector<collision::HumanCapsule>> human = action::HumanForPlanning(presence, *scene, *world, *start);
  if (!human.ok()) return human.status();
  action::ActionPlanningOptions options = options_;
  options.human = *std::move(human);
  // A free object the slot accepts: the goal generation takes only free objects.
  const action::ObjectSelector selector{slot->required_tags, {}};
  return action::PlanAction(*scene, *world, ik_, action::PickAndPlace(), selector, *slot_label, *start, options);
}

}  // namespace tandem::execution
