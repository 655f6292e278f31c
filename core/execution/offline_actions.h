#pragma once
// The movement-level baseline's robot actions (Pellegrinelli et al. 2017), planned before the execution and
// replayed in it. The process plan chose each slot's cube; each of the robot's tasks is planned offline with
// that cube, in the robot's planned order from where the one before ends, on the scene as the robot's own
// placements leave it (the human's are not known ahead) and beside the human standing idle. In execution a
// replayed action is checked against what the offline phase could not see: the human as they are now, and
// the objects moved or placed since. A collision is a failure of the action, as any other.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/action/action_planner.h"
#include "core/action/pick_and_place.h"
#include "core/collision/collision_world.h"
#include "core/common/termination.h"
#include "core/model/process_model.h"
#include "core/model/scene.h"
#include "core/robot/inverse_kinematics.h"

namespace tandem::execution {

struct OfflineActions {
  model::Scene scene;                                 // as the offline phase found it
  std::map<std::string, std::string> cube_of_task;    // the plan's cubes, robot and human tasks
  std::map<std::string, action::ActionPlan> actions;  // the robot's tasks, by task id
};

using WorldOf = std::function<absl::StatusOr<std::shared_ptr<const collision::CollisionWorld>>(const model::Scene&)>;

// Plans `robot_tasks` (mosaic pick-and-places, in the robot's planned order) with the cubes `cube_of_task`
// gives them, as `policy` plans an action (its budget, seed, safety; its object, slot, start and human are
// set here). INVALID_ARGUMENT for a task that is not a mosaic pick-and-place or has no cube;
// FAILED_PRECONDITION naming the task whose action cannot be planned; the termination's statuses.
absl::StatusOr<OfflineActions> PlanOfflineActions(const model::Scene& scene, const WorldOf& world_of,
                                                  const robot::InverseKinematics& ik,
                                                  const action::PickAndPlaceRequest& policy,
                                                  const std::vector<std::string>& robot_tasks,
                                                  std::map<std::string, std::string> cube_of_task,
                                                  const Termination& termination);

// The robot workers' tasks in `plan`, each robot's in its timeline's order: the order the offline phase
// plans them in.
std::vector<std::string> RobotTasksInOrder(const model::ProcessModel& model, const model::ProcessPlan& plan);

// Once the offline actions are planned, how long the robot's tasks take is known: `model`'s robot durations
// become theirs (nominal), and `plan` is re-timed with them, its allocation, order and cubes kept (a
// FEASIBLE search from it stops at it). The re-timed plan, or PlanProcess's error.
absl::StatusOr<model::ProcessPlan> RetimeWithOfflineActions(model::ProcessModel& model, const model::ProcessPlan& plan,
                                                            const OfflineActions& offline, std::uint64_t seed,
                                                            const Termination& termination);

// Whether `action` (planned offline on `offline`) still applies in `now` with the robot at `start`: it
// starts there and its cube is free where it was. OK, or FAILED_PRECONDITION saying which is not so.
absl::Status ReplayApplies(const model::Scene& offline, const model::Scene& now, const action::ActionPlan& action,
                           const std::vector<double>& start);

// Whether `action` (planned offline on `offline`, applying in `now`) can be replayed in `now`, whose
// collision world is `world`: every state of its trajectories keeps `safety` from `human`, and touches none
// of the objects moved, placed or added since `offline` (the rest was checked when it was planned), its
// cube carried from the grasp to the place. OK, or FAILED_PRECONDITION naming the movement and what it
// would meet.
absl::Status CheckReplay(const model::Scene& offline, const model::Scene& now,
                         std::shared_ptr<const collision::CollisionWorld> world, const robot::InverseKinematics& ik,
                         const action::ActionPlan& action, const std::vector<double>& start,
                         const std::vector<collision::HumanCapsule>& human, const collision::SafetyMargin& safety);

}  // namespace tandem::execution
