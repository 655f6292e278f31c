#include "core/execution/scene_action_planner.h"

#include "core/action/human_posture.h"
#include "core/common/str_cat.h"
#include "core/robot/joint_vector.h"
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
  if (offline_) {
    if (auto replayed = Replay(request.task_id, *scene, *world, task)) return *std::move(replayed);
  }
  auto planned = action::PlanPickAndPlace(*scene, *world, ik_, task, path_cache_, {});
  if (planned.ok()) RememberPick(request.task_id, *scene, *planned);
  return planned;
}

void SceneActionPlanner::RememberPick(const std::string& task_id, const model::Scene& scene,
                                      const action::ActionPlan& action) {
  if (const model::Object* object = model::FindObject(scene, action.object_id)) {
    picks_[task_id] = {object->id, object->pose.position};
  }
}

std::optional<absl::StatusOr<action::ActionPlan>> SceneActionPlanner::Replay(
    const std::string& task_id, const model::Scene& scene, const std::shared_ptr<const collision::CollisionWorld>& world,
    action::PickAndPlaceRequest& task) {
  const auto cube = offline_->cube_of_task.find(task_id);
  const auto stored = offline_->actions.find(task_id);
  if (cube != offline_->cube_of_task.end()) {
    // The plan's cube while it is free; otherwise the slot's tags alone.
    const model::Object* object = model::FindObject(scene, cube->second);
    if (object != nullptr && object->state == model::ObjectState::kFree) task.object.object_id = cube->second;
  }
  auto start = robot::JointVector(world->robot(), scene.robot, "stored robot configuration");
  if (!start.ok()) return absl::StatusOr<action::ActionPlan>(start.status());
  if (stored != offline_->actions.end()) {
    // One that no longer applies (the plan moved on: another order, its cube gone) is planned online.
    if (!ReplayApplies(offline_->scene, scene, stored->second, *start).ok()) return std::nullopt;
    auto human = action::HumanForPlanning(task.human, scene, world, *start, task.safety);
    if (!human.ok()) return absl::StatusOr<action::ActionPlan>(human.status());
    const absl::Status replayable =
        CheckReplay(offline_->scene, scene, world, ik_, stored->second, *start, *human, task.safety);
    if (replayable.ok()) {
      action::ActionPlan replay = stored->second;
      replay.planning_time_s = 0.0;  // planned offline
      for (action::PlannedMovement& movement : replay.movements) movement.source = action::PathSource::kCacheHit;
      RememberPick(task_id, scene, replay);
      return absl::StatusOr<action::ActionPlan>(std::move(replay));
    }
    return absl::StatusOr<action::ActionPlan>(absl::Status(replayable.code(), StrCat("task ", task_id, ": ", replayable.message())));
  }
  return std::nullopt;
}

std::optional<PlannedPick> SceneActionPlanner::PickOf(const std::string& task_id) const {
  const auto found = picks_.find(task_id);
  if (found == picks_.end()) return std::nullopt;
  return found->second;
}

}  // namespace tandem::execution
