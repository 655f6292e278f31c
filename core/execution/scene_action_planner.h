#pragma once
// Online geometric reasoning for the executive: a mosaic robot task (PickPlace_<slot>) becomes the action
// planner's pick-and-place of a free object with the slot's required tags into the slot, planned against
// the scene as it is at dispatch time (read through `scene`), from the robot's stored configuration, around
// the human reaching for the slot of the human task under way (standing, arms hanging, when there is none).

#include <functional>
#include <map>
#include <optional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/action/action_planner.h"
#include "core/action/pick_and_place.h"
#include "core/collision/collision_world.h"
#include "core/execution/executive.h"
#include "core/execution/offline_actions.h"
#include "core/execution/planned_pick.h"
#include "core/model/scene.h"
#include "core/robot/inverse_kinematics.h"

namespace tandem::execution {

class SceneActionPlanner final : public RobotActionPlanner {
 public:
  using SceneSource = std::function<absl::StatusOr<model::Scene>()>;
  using WorldSource = std::function<absl::StatusOr<std::shared_ptr<const collision::CollisionWorld>>(const model::Scene&)>;
  // The cubes offered to a human task (object_offers.h); empty if none were.
  using OfferSource = std::function<std::vector<std::string>(const std::string& human_task_id)>;

  // `policy` gives the strategy, the per-movement budget and the seed (its object, slot, start and human
  // are set per task); `path_cache` is PRECOMPUTED's. `ik` and the cache must outlive the planner.
  // An action never takes a cube that `offers` says a human task in flight was offered.
  SceneActionPlanner(SceneSource scene, WorldSource world, const robot::InverseKinematics& ik,
                     action::PickAndPlaceRequest policy, action::PathCache* path_cache = nullptr,
                     OfferSource offers = {});

  // INVALID_ARGUMENT for a task that is not a mosaic pick-and-place; the scene's, the human's and the
  // action planner's errors as they come (each means: no action now).
  absl::StatusOr<action::ActionPlan> Plan(const RobotActionRequest& request) override;

  // The cube the last action planned for `task_id` picks, where the scene it was planned on had it.
  std::optional<PlannedPick> PickOf(const std::string& task_id) const;

  // The movement-level baseline: its tasks' actions replayed from `offline` (CheckReplay: a collision is
  // an error, as an action that cannot be planned). A task whose action no longer applies (a replan moved
  // the robot's order, its cube moved or was taken) is planned online with its cube if still free, else
  // with any the slot accepts.
  void ReplayOffline(OfflineActions offline) { offline_ = std::move(offline); }

 private:
  SceneSource scene_;
  WorldSource world_;
  const robot::InverseKinematics& ik_;
  action::PickAndPlaceRequest policy_;
  action::PathCache* path_cache_;
  OfferSource offers_;
  // The replay of `task_id`'s offline action, or its refusal; nullopt when it no longer applies (`task` then
  // names the plan's cube if it is still free).
  std::optional<absl::StatusOr<action::ActionPlan>> Replay(const std::string& task_id, const model::Scene& scene,
                                                           const std::shared_ptr<const collision::CollisionWorld>& world,
                                                           action::PickAndPlaceRequest& task);
  // Remembers the cube `action` of `task_id` picks, where `scene` has it.
  void RememberPick(const std::string& task_id, const model::Scene& scene, const action::ActionPlan& action);

  std::map<std::string, PlannedPick> picks_;  // by task
  std::optional<OfflineActions> offline_;
};

}  // namespace tandem::execution
