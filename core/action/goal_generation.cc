#include "core/action/goal_generation.h"

#include "core/robot/tool_pose.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <tuple>
#include <utility>

#include "absl/status/status.h"
#include "core/common/str_cat.h"
#include "core/model/eigen_pose.h"

namespace tandem::action {
namespace {

std::string TagsText(const model::Tags& tags) {
  std::string text = "{";
  for (const auto& [key, value] : tags) {
    text += StrCat(text.size() > 1 ? ", " : "", key, ": ", value);
  }
  return text + "}";
}

absl::StatusOr<std::vector<const model::Object*>> SelectObjects(const model::Scene& scene,
                                                                const ObjectSelector& selector) {
  std::vector<const model::Object*> selected;
  if (!selector.object_id.empty()) {
    const auto it = std::find_if(scene.objects.begin(), scene.objects.end(),
                                 [&](const model::Object& o) { return o.id == selector.object_id; });
    if (it == scene.objects.end()) return absl::NotFoundError(StrCat("object ", selector.object_id, " unknown"));
    if (selector.excluded_ids.count(it->id)) {
      return absl::FailedPreconditionError(StrCat("object ", it->id, " is excluded (a human may be reaching for it)"));
    }
    if (it->state != model::ObjectState::kFree) {
      return absl::FailedPreconditionError(
          StrCat("object ", it->id, " is not free (", model::ToString(it->state), ")"));
    }
    selected.push_back(&*it);
    return selected;
  }
  int excluded = 0;
  for (const model::Object& object : scene.objects) {
    if (object.state == model::ObjectState::kFree && model::HasAllTags(object.tags, selector.tags)) {
      if (selector.excluded_ids.count(object.id)) {
        ++excluded;
      } else {
        selected.push_back(&object);
      }
    }
  }
  if (selected.empty()) {
    return absl::FailedPreconditionError(
        StrCat("no free object with tags ", TagsText(selector.tags),
               excluded > 0 ? StrCat(" but the ", excluded, " a human may be reaching for") : std::string()));
  }
  std::sort(selected.begin(), selected.end(), [](auto* a, auto* b) { return a->id < b->id; });
  return selected;
}

// Yaw of a pose about the vertical (objects and slots lie flat on the table).
double Yaw(const Eigen::Isometry3d& pose) {
  const Eigen::Vector3d x = pose.linear().col(0);
  return std::atan2(x.y(), x.x());
}

std::vector<Grasp> TopGrasps(const model::Object& object, const Eigen::Isometry3d& slot_pose, int symmetry) {
  const Eigen::Isometry3d object_pose = model::ToIsometry(object.pose);
  const double object_yaw = Yaw(object_pose);
  const double slot_yaw = Yaw(slot_pose);
  std::vector<Grasp> grasps;
  for (int k = 0; k < symmetry; ++k) {
    Grasp grasp;
    grasp.yaw = 2.0 * std::numbers::pi * k / symmetry;
    grasp.tcp_pose = robot::TopDownToolPose(object_pose.translation(), object_yaw + grasp.yaw);
    grasp.object_in_tcp = grasp.tcp_pose.inverse() * object_pose;
    // The object keeps its grasp: placed, it has the slot's yaw, so the tcp has slot yaw + grasp yaw.
    grasp.place_tcp_pose = robot::TopDownToolPose(slot_pose.translation(), slot_yaw + grasp.yaw);
    grasps.push_back(grasp);
  }
  return grasps;
}

Eigen::Isometry3d Raised(Eigen::Isometry3d pose, double height) {
  pose.translation().z() += height;
  return pose;
}

// Where the tcp is at the end of a move, and whether the object then hangs from it.
Eigen::Isometry3d TargetPose(TargetKind target, const Grasp& grasp, double approach) {
  switch (target) {
    case TargetKind::kPrePick:
    case TargetKind::kPostGrasp: return Raised(grasp.tcp_pose, approach);
    case TargetKind::kPick: return grasp.tcp_pose;
    case TargetKind::kPrePlace: return Raised(grasp.place_tcp_pose, approach);
    case TargetKind::kPlace: return grasp.place_tcp_pose;
    case TargetKind::kPostPlace: return Raised(grasp.place_tcp_pose, approach);
  }
  return grasp.tcp_pose;
}

}  // namespace

collision::AttachedObject CarriedObject(const model::Object& object, const Grasp& grasp) {
  collision::AttachedObject attached;
  attached.id = object.id;
  attached.shape = model::Box{{object.size.x - 2 * kCarriedObjectMargin, object.size.y - 2 * kCarriedObjectMargin,
                               object.size.z - 2 * kCarriedObjectMargin}};
  attached.pose_in_link = grasp.object_in_tcp;
  return attached;
}

namespace {

// Sets the checker up for the end of `movement` with `object` held by `grasp` or about to be grasped.
absl::Status PrepareChecker(const Movement& movement, const model::Object& object, const Grasp& grasp,
                            collision::CollisionChecker& checker) {
  checker.Detach();
  if (movement.object_attached) {
    if (absl::Status s = checker.SetAllowedObjects({}); !s.ok()) return s;
    return checker.Attach(CarriedObject(object, grasp));
  }
  // At the grasp the fingers touch the object; anywhere else it is an obstacle like the rest.
  std::vector<std::string> allowed;
  if (movement.target == TargetKind::kPick) allowed.push_back(object.id);
  return checker.SetAllowedObjects(allowed);
}

// At most `limit` goals, one from each (object, grasp) group in turn; `goals` sorted by group.
std::vector<Goal> RoundRobin(std::vector<Goal> goals, int limit) {
  if (limit <= 0 || static_cast<int>(goals.size()) <= limit) return goals;
  std::vector<std::vector<Goal>> groups;
  for (Goal& goal : goals) {
    if (groups.empty() || groups.back().front().object_id != goal.object_id ||
        groups.back().front().grasp_index != goal.grasp_index) {
      groups.emplace_back();
    }
    groups.back().push_back(std::move(goal));
  }
  std::vector<Goal> kept;
  for (std::size_t round = 0; static_cast<int>(kept.size()) < limit; ++round) {
    for (auto& group : groups) {
      if (round < group.size() && static_cast<int>(kept.size()) < limit) kept.push_back(std::move(group[round]));
    }
  }
  std::sort(kept.begin(), kept.end(), [](const Goal& a, const Goal& b) {
    return std::tie(a.object_id, a.grasp_index, a.q) < std::tie(b.object_id, b.grasp_index, b.q);
  });
  return kept;
}

absl::StatusOr<MovementGoals> GoalsOfMovement(const Movement& movement, const ActionModel& action,
                                              const std::vector<const model::Object*>& objects,
                                              const std::vector<ObjectGrasps>& grasps,
                                              const robot::InverseKinematics& ik, collision::CollisionChecker& checker,
                                              const GoalGenerationOptions& options, const Termination& termination) {
  const Eigen::Isometry3d base_inverse = checker.world().robot_base().inverse();
  robot::IkOptions ik_options;
  ik_options.track_resolution = options.track_resolution;
  ik_options.turn_copies = options.turn_copies;
  ik_options.seed = options.seed;
  MovementGoals result;
  result.movement = movement.name;
  result.target = movement.target;
  // The place-side poses depend on the slot and the grasp index only: solve them once for all objects.
  const bool at_slot = movement.target == TargetKind::kPrePlace || movement.target == TargetKind::kPlace ||
                       movement.target == TargetKind::kPostPlace;
  std::map<std::size_t, std::vector<std::vector<double>>> slot_solutions;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    for (std::size_t g = 0; g < grasps[i].grasps.size(); ++g) {
      if (termination.Cancelled()) return absl::CancelledError("goal generation cancelled");
      if (termination.Expired()) return absl::DeadlineExceededError("goal generation ran out of time");
      const Grasp& grasp = grasps[i].grasps[g];
      std::vector<std::vector<double>> own;
      const std::vector<std::vector<double>>* solutions = nullptr;
      if (const auto it = slot_solutions.find(g); at_slot && it != slot_solutions.end()) solutions = &it->second;
      if (solutions == nullptr) {
        absl::StatusOr<robot::IkResult> solved =
            ik.Solve(base_inverse * TargetPose(movement.target, grasp, action.approach_offset_m), ik_options);
        if (!solved.ok()) return solved.status();
        solutions = at_slot ? &(slot_solutions[g] = std::move(solved->solutions)) : &(own = std::move(solved->solutions));
      }
      if (absl::Status s = PrepareChecker(movement, *objects[i], grasp, checker); !s.ok()) return s;
      // IK solutions come sorted and distinct per pose, and objects and grasps in order: goals stay sorted.
      for (const std::vector<double>& q : *solutions) {
        if (checker.IsValid(q)) result.goals.push_back({objects[i]->id, static_cast<int>(g), q});
      }
    }
  }
  return result;
}

// Keeps only the goals of (object, grasp) pairs that reach every movement: choosing the pre_pick goal of
// a cube whose pick is blocked (say by its neighbours in the supply) would lead the planner into a dead end.
absl::Status KeepCompletePairs(std::vector<MovementGoals>& movements) {
  using Pair = std::pair<std::string, int>;
  std::set<Pair> complete;
  for (std::size_t m = 0; m < movements.size(); ++m) {
    std::set<Pair> pairs;
    for (const Goal& goal : movements[m].goals) {
      if (m == 0 || complete.count({goal.object_id, goal.grasp_index})) pairs.insert({goal.object_id, goal.grasp_index});
    }
    complete = std::move(pairs);
  }
  if (complete.empty()) {
    return absl::FailedPreconditionError("no object and grasp with a collision-free configuration for every movement");
  }
  for (MovementGoals& movement : movements) {
    std::erase_if(movement.goals, [&](const Goal& g) { return !complete.count({g.object_id, g.grasp_index}); });
  }
  return absl::OkStatus();
}

}  // namespace


absl::StatusOr<ActionGoals> GenerateGoals(const model::Scene& scene, const ActionModel& action,
                                          const ObjectSelector& selector, std::string_view slot_label,
                                          const robot::InverseKinematics& ik, collision::CollisionChecker& checker,
                                          const GoalGenerationOptions& options, const Termination& termination) {
  const model::Slot* slot = model::FindSlot(scene, slot_label);
  if (slot == nullptr) return absl::NotFoundError(StrCat("slot ", slot_label, " unknown"));
  if (options.cube_yaw_symmetry < 1) {
    return absl::InvalidArgumentError(StrCat("cube_yaw_symmetry must be >= 1, got ", options.cube_yaw_symmetry));
  }
  absl::StatusOr<std::vector<const model::Object*>> objects = SelectObjects(scene, selector);
  if (!objects.ok()) return objects.status();

  ActionGoals result;
  const Eigen::Isometry3d slot_pose = model::ToIsometry(slot->pose);
  for (const model::Object* object : *objects) {
    result.objects.push_back({object->id, TopGrasps(*object, slot_pose, options.cube_yaw_symmetry)});
  }
  absl::Status status;
  for (const Movement& movement : action.movements) {
    if (movement.kind != MovementKind::kMove) continue;
    absl::StatusOr<MovementGoals> goals = GoalsOfMovement(movement, action, *objects, result.objects, ik, checker, options, termination);
    if (!goals.ok()) {
      status = goals.status();
      break;
    }
    if (goals->goals.empty()) {
      status = absl::FailedPreconditionError(
          StrCat("no collision-free configuration for movement ", movement.name, " of any object"));
      break;
    }
    result.movements.push_back(*std::move(goals));
  }
  checker.Detach();
  (void)checker.SetAllowedObjects({});  // empty list: cannot fail
  if (!status.ok()) return status;
  if (absl::Status s = KeepCompletePairs(result.movements); !s.ok()) return s;
  for (MovementGoals& movement : result.movements) {
    movement.goals = RoundRobin(std::move(movement.goals), options.max_goals_per_movement);
  }
  return result;
}

}  // namespace tandem::action
