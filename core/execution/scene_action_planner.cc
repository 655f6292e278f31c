#include "core/execution/scene_action_planner.h"

#include "core/common/str_cat.h"
#include "core/process/mosaic_model.h"

namespace tandem::execution {

SceneActionPlanner::SceneActionPlanner(SceneSource scene, WorldSource world, const robot::InverseKinematics& ik,
                                       action::PickAndPlaceRequest policy, action::PathCache* path_cache,
                                       OfferSource offers)
    : scene_(std::move(scene)),
      world_(std::move(world)),
      ik_(ik),
      policy_(std::move(policy)),
      path_cache_(path_cache),
      offers_(std::move(offers)) {}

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

  action::PickAndPlaceRequest task = policy_;
  for (const std::string& human_task : request.concurrent_human_tasks) {
    if (auto reached = process::SlotOfMosaicTask(human_task)) {
      task.human.reach_slot_label = *reached;
      break;
    }
  }
  // A free object the slot accepts (goal generation takes only free objects), from where the robot stands,
  // and none offered to a human at work: the human may be reaching for it.
  task.object = {slot->required_tags, {}, {}};
  if (offers_) {
    for (const std::string& human_task : request.concurrent_human_tasks) {
      for (std::string& offered : offers_(human_task)) task.object.excluded_ids.insert(std::move(offered));
    }
  }
  task.slot_label = *slot_label;
  task.start.reset();
  auto planned = action::PlanPickAndPlace(*scene, *world, ik_, task, path_cache_, {});
  if (planned.ok()) {
    for (const model::Object& object : scene->objects) {
      if (object.id == planned->object_id) picks_[request.task_id] = {object.id, object.pose.position};
    }
  }
  return planned;
}

std::optional<PlannedPick> SceneActionPlanner::PickOf(const std::string& task_id) const {
  const auto found = picks_.find(task_id);
  if (found == picks_.end()) return std::nullopt;
  return found->second;
}

}  // namespace tandem::execution
