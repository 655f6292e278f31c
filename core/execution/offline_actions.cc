#include "core/execution/offline_actions.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "core/collision/collision_checker.h"
#include "core/collision/motion_validator.h"
#include "core/model/eigen_pose.h"
#include "core/common/str_cat.h"
#include "core/process/mosaic_model.h"
#include "core/process/process_planner.h"

namespace tandem::execution {
namespace {

// The objects of `now` that the offline phase saw as they are: where it planned around them, they still are.
std::vector<std::string> UnchangedSince(const model::Scene& offline, const model::Scene& now) {
  std::vector<std::string> unchanged;
  for (const model::Object& object : now.objects) {
    const model::Object* before = model::FindObject(offline, object.id);
    if (before != nullptr && *before == object) unchanged.push_back(object.id);
  }
  return unchanged;
}

}  // namespace

absl::StatusOr<OfflineActions> PlanOfflineActions(const model::Scene& scene, const WorldOf& world_of,
                                                  const robot::InverseKinematics& ik,
                                                  const action::PickAndPlaceRequest& policy,
                                                  const std::vector<std::string>& robot_tasks,
                                                  std::map<std::string, std::string> cube_of_task,
                                                  const Termination& termination) {
  OfflineActions offline{scene, std::move(cube_of_task), {}};
  model::Scene planned = scene;  // as the robot's own placements leave it
  std::optional<model::RobotConfiguration> start;
  for (const std::string& task : robot_tasks) {
    const std::optional<std::string> slot = process::SlotOfMosaicTask(task);
    if (!slot) return absl::InvalidArgumentError(StrCat("task ", task, " is not a mosaic pick-and-place (PickPlace_<slot>)"));
    const auto cube = offline.cube_of_task.find(task);
    if (cube == offline.cube_of_task.end()) return absl::InvalidArgumentError(StrCat("task ", task, " has no cube in the plan"));
    auto world = world_of(planned);
    if (!world.ok()) return world.status();
    action::PickAndPlaceRequest request = policy;
    request.object = {{}, cube->second, {}};
    request.slot_label = *slot;
    request.start = start;
    request.human = {};  // standing idle: where the human will be is not known ahead
    auto action = action::PlanPickAndPlace(planned, *world, ik, request, nullptr, termination);
    if (!action.ok()) {
      return absl::Status(action.status().code(),
                          StrCat("offline action of ", task, " (", cube->second, "): ", action.status().message()));
    }
    model::PlaceObjectInSlot(planned, cube->second, *slot);
    start = model::RobotConfiguration{(*world)->robot().joint_names(), action->movements.back().goal};
    offline.actions[task] = *std::move(action);
  }
  return offline;
}

std::vector<std::string> RobotTasksInOrder(const model::ProcessModel& model, const model::ProcessPlan& plan) {
  std::vector<std::string> tasks;
  for (const model::PlannedTimeline& timeline : plan.timelines) {
    const auto worker = std::find_if(model.workers.begin(), model.workers.end(),
                                     [&](const model::Worker& w) { return w.id == timeline.worker_id; });
    if (worker == model.workers.end() || worker->kind != model::WorkerKind::kRobot) continue;
    for (const model::PlannedToken& token : timeline.tokens) tasks.push_back(token.value);
  }
  return tasks;
}

absl::StatusOr<model::ProcessPlan> RetimeWithOfflineActions(model::ProcessModel& model, const model::ProcessPlan& plan,
                                                            const OfflineActions& offline, std::uint64_t seed,
                                                            const Termination& termination) {
  std::set<std::string> robots;
  for (const model::Worker& worker : model.workers) {
    if (worker.kind == model::WorkerKind::kRobot) robots.insert(worker.id);
  }
  for (model::Task& task : model.tasks) {
    const auto action = offline.actions.find(task.id);
    if (action == offline.actions.end()) continue;
    for (model::TaskDuration& duration : task.durations) {
      if (robots.count(duration.worker_id)) duration.nominal_s = action->second.duration_s;
    }
  }
  process::ProcessPlanningOptions retime;
  retime.strategy = timeline::Strategy::kFeasible;
  retime.seed = seed;
  retime.warm_start = plan;
  auto retimed = process::PlanProcess(model, retime, termination);
  if (!retimed.ok()) return retimed.status();
  return std::move(retimed->plan);
}

absl::Status ReplayApplies(const model::Scene& offline, const model::Scene& now, const action::ActionPlan& action,
                           const std::vector<double>& start) {
  constexpr double kStartTolerance = 1e-3;  // rad, m: a configuration stored and read back
  const auto first = std::find_if(action.movements.begin(), action.movements.end(),
                                  [](const action::PlannedMovement& m) { return !m.trajectory.samples.empty(); });
  if (first == action.movements.end()) return absl::FailedPreconditionError("the action has no trajectory");
  const std::vector<double>& begins = first->trajectory.samples.front().positions;
  for (size_t j = 0; j < begins.size() && j < start.size(); ++j) {
    if (std::abs(begins[j] - start[j]) > kStartTolerance) {
      return absl::FailedPreconditionError(StrCat("the action starts ", std::abs(begins[j] - start[j]),
                                                  " from where the robot stands (joint ", j, ")"));
    }
  }
  const model::Object* cube = model::FindObject(now, action.object_id);
  const model::Object* cube_before = model::FindObject(offline, action.object_id);
  if (cube == nullptr || cube_before == nullptr || cube->state != model::ObjectState::kFree ||
      !(cube->pose == cube_before->pose)) {
    return absl::FailedPreconditionError(StrCat("its cube ", action.object_id, " is no longer free where it was planned"));
  }
  return absl::OkStatus();
}

absl::Status CheckReplay(const model::Scene& offline, const model::Scene& now,
                         std::shared_ptr<const collision::CollisionWorld> world, const robot::InverseKinematics& ik,
                         const action::ActionPlan& action, const std::vector<double>& start,
                         const std::vector<collision::HumanCapsule>& human, const collision::SafetyMargin& safety) {
  if (auto applies = ReplayApplies(offline, now, action, start); !applies.ok()) return applies;
  const model::Object* cube = model::FindObject(now, action.object_id);
  collision::CollisionChecker checker(std::move(world), safety);
  // The objects the offline phase checked, as they were then, are not checked again; the fixtures and the
  // objects moved or placed since are checked for contact (the place pose comes closer than the margin to
  // the table and the neighbouring cubes, as the planner allows there), and the human with the whole margin.
  std::vector<std::string> seen = UnchangedSince(offline, now);
  seen.push_back(action.object_id);
  std::vector<std::string> exact;
  for (const model::Obstacle& obstacle : now.obstacles) exact.push_back(obstacle.id);
  for (const model::Object& object : now.objects) {
    if (std::find(seen.begin(), seen.end(), object.id) == seen.end()) exact.push_back(object.id);
  }
  if (auto s = checker.SetAllowedObjects(seen); !s.ok()) return s;
  if (auto s = checker.SetMarginExempt(exact); !s.ok()) return s;
  if (auto s = checker.SetHumanCapsules(human); !s.ok()) return s;
  collision::MotionValidator validator(checker);
  bool holding = false;
  for (const action::PlannedMovement& movement : action.movements) {
    if (movement.name == "close_gripper" && !holding) {
      // Held as the place pose holds it: at the grasp, the cube where the scene has it.
      const auto pick = std::find_if(action.movements.begin(), action.movements.end(),
                                     [](const action::PlannedMovement& m) { return m.name == "pick"; });
      if (pick == action.movements.end()) return absl::FailedPreconditionError("the replayed action has no pick");
      const Eigen::Isometry3d tip = model::ToIsometry(now.robot_base) * ik.kinematics().TipPose(pick->goal);
      collision::AttachedObject carried{cube->id, model::Box{cube->size}, "", tip.inverse() * model::ToIsometry(cube->pose)};
      if (auto s = checker.Attach(carried); !s.ok()) return s;
      holding = true;
    } else if (movement.name == "open_gripper" && holding) {
      checker.Detach();
      holding = false;
    }
    const auto& samples = movement.trajectory.samples;
    for (size_t i = 1; i < samples.size(); ++i) {
      const collision::MotionCheck check = validator.Check(samples[i - 1].positions, samples[i].positions);
      if (check.valid) continue;
      std::vector<double> q(samples[i].positions.size());
      for (size_t j = 0; j < q.size(); ++j) {
        q[j] = samples[i - 1].positions[j] + check.first_invalid_fraction * (samples[i].positions[j] - samples[i - 1].positions[j]);
      }
      const std::optional<collision::Contact> contact = checker.FirstContact(q);
      return absl::FailedPreconditionError(StrCat("the replayed movement ", movement.name, " would meet ",
                                                  contact ? contact->other.name : std::string("the human's margin"),
                                                  " at ", samples[i - 1].time_s, " s of it"));
    }
  }
  return absl::OkStatus();
}

}  // namespace tandem::execution
