#include "core/action/goal_generation.h"

#include "core/robot/tool_pose.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <tuple>
#include <utility>

#include "absl/status/status.h"
#include "core/common/stopwatch.h"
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
    const model::Object* it = model::FindObject(scene, selector.object_id);
    if (it == nullptr) return absl::NotFoundError(StrCat("object ", selector.object_id, " unknown"));
    if (selector.excluded_ids.count(it->id)) {
      return absl::FailedPreconditionError(StrCat("object ", it->id, " is excluded (a human may be reaching for it)"));
    }
    if (it->state != model::ObjectState::kFree) {
      return absl::FailedPreconditionError(
          StrCat("object ", it->id, " is not free (", model::ToString(it->state), ")"));
    }
    selected.push_back(it);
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

// The id a carried object takes in the shared check of GoalsOfMovement: no scene object's (ids are
// [A-Za-z0-9_.:-]), so that no scene copy is left out of the check.
constexpr const char* kSharedCarriedId = "(carried)";

collision::AttachedObject CarriedObject(const model::Object& object, const Grasp& grasp) {
  collision::AttachedObject attached;
  attached.id = object.id;
  attached.shape = model::Box{object.size};
  attached.pose_in_link = grasp.object_in_tcp;
  return attached;
}

bool ReachesDown(TargetKind target, bool at_goal) {
  switch (target) {
    case TargetKind::kPick:
    case TargetKind::kPlace: return true;
    case TargetKind::kPostGrasp:
    case TargetKind::kPostPlace: return !at_goal;
    case TargetKind::kPrePick:
    case TargetKind::kPrePlace: return false;
  }
  return false;
}

std::vector<std::string> ContactEntities(const model::Scene& scene, const Eigen::Vector3d& position,
                                         const model::Vector3& object_size) {
  std::vector<std::string> ids;
  // A point 5 mm under the object's bottom face lies inside what it rests on.
  const Eigen::Vector3d below = position - Eigen::Vector3d(0, 0, object_size.z / 2 + 0.005);
  for (const model::Obstacle& obstacle : scene.obstacles) {
    const auto* box = std::get_if<model::Box>(&obstacle.shape);
    if (box == nullptr) continue;
    const Eigen::Vector3d local = model::ToIsometry(obstacle.pose).inverse() * below;
    const Eigen::Vector3d half(box->size.x / 2, box->size.y / 2, box->size.z / 2);
    if ((local.cwiseAbs().array() <= half.array()).all()) ids.push_back(obstacle.id);
  }
  for (const model::Object& object : scene.objects) {
    const Eigen::Vector2d offset(object.pose.position.x - position.x(), object.pose.position.y - position.y());
    if (offset.norm() <= kContactNeighbourhood) ids.push_back(object.id);
  }
  return ids;
}

namespace {

// The contact entities of `object` with its centre at `where`, and the object itself.
std::vector<std::string> ContactsAndObject(const model::Scene& scene, const model::Pose& where,
                                           const model::Object& object) {
  std::vector<std::string> ids = ContactEntities(scene, model::ToIsometry(where).translation(), object.size);
  if (std::find(ids.begin(), ids.end(), object.id) == ids.end()) ids.push_back(object.id);
  return ids;
}

}  // namespace

std::vector<std::string> PickExempt(const model::Scene& scene, const model::Object& object) {
  return ContactsAndObject(scene, object.pose, object);
}

std::vector<std::string> PlaceExempt(const model::Scene& scene, const model::Slot& slot, const model::Object& object) {
  return ContactsAndObject(scene, slot.pose, object);
}

namespace {

bool AtSlot(TargetKind target) {
  return target == TargetKind::kPrePlace || target == TargetKind::kPlace || target == TargetKind::kPostPlace;
}

// The entities exempt from the margin at the end of `movement` with `object`: the contact entities of the
// grasp or the place where the goal reaches down to it, else none.
std::vector<std::string> GoalExempt(const model::Scene& scene, const model::Slot& slot, const Movement& movement,
                                    const model::Object& object) {
  if (!ReachesDown(movement.target, /*at_goal=*/true)) return {};
  const model::Pose& where = AtSlot(movement.target) ? slot.pose : object.pose;
  return ContactEntities(scene, model::ToIsometry(where).translation(), object.size);
}

// Sets the checker up for the end of `movement` with `object` held by `grasp` or about to be grasped;
// `exempt` are the entities the margin does not apply to there.
absl::Status PrepareChecker(const Movement& movement, const model::Object& object, const Grasp& grasp,
                            std::span<const std::string> exempt, collision::CollisionChecker& checker) {
  checker.Detach();
  if (absl::Status s = checker.SetMarginExempt(exempt); !s.ok()) return s;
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

// The id of the scene object `contact` touches; empty when it touches something else.
std::string ObjectTouched(const collision::Contact& contact) {
  return contact.other.kind == collision::EntityKind::kObject ? contact.other.name : std::string();
}

// What the approach above an (object, grasp) found, for the retreat from it: both are the same pose, so
// the same IK solutions, and a configuration that touched anything but the object's own scene copy on the
// way in touches it again on the way out (the robot stands the same, and only that copy leaves the check
// when the object is held).
struct Approach {
  std::vector<std::vector<double>> solutions;
  std::vector<bool> blocked_for_good;
};
using Approaches = std::map<std::pair<std::size_t, std::size_t>, Approach>;  // by (object, grasp) index

using Clock = std::chrono::steady_clock;

// The goals of one movement, an (object, grasp) pair at a time, with what can be solved and checked once
// for many pairs. `approaches` is filled by the pre-pick movement and read by the post-grasp one.
class MovementGoalSearch {
 public:
  MovementGoalSearch(const model::Scene& scene, const model::Slot& slot, const Movement& movement,
                     const ActionModel& action, const std::vector<const model::Object*>& objects,
                     const std::vector<ObjectGrasps>& grasps, Approaches& approaches,
                     const robot::InverseKinematics& ik, collision::CollisionChecker& checker,
                     const GoalGenerationOptions& options)
      : scene_(scene),
        slot_(slot),
        movement_(movement),
        action_(action),
        objects_(objects),
        grasps_(grasps),
        approaches_(approaches),
        ik_(ik),
        checker_(checker),
        options_(options),
        base_inverse_(checker.world().robot_base().inverse()),
        at_slot_(AtSlot(movement.target)) {
    ik_options_.track_resolution = options.track_resolution;
    ik_options_.turn_copies = options.turn_copies;
    ik_options_.seed = options.seed;
    result_.movement = movement.name;
    result_.target = movement.target;
    // The margin does not hold against the table and the neighbours at the grasp and the place goals.
    if (ReachesDown(movement.target, /*at_goal=*/true) && at_slot_) {
      slot_contacts_ = GoalExempt(scene, slot, movement, *objects.front());
    }
    for (const model::Object* object : objects) candidate_ids_.insert(object->id);
  }

  // The goals of object i held by its grasp g.
  absl::Status AddPair(std::size_t i, std::size_t g, double& ik_s, double& collision_s) {
    const Grasp& grasp = grasps_[i].grasps[g];
    std::vector<std::vector<double>> own;
    const Approach* approach = nullptr;
    absl::StatusOr<const std::vector<std::vector<double>>*> solutions = SolutionsOf(i, g, grasp, own, approach, ik_s);
    if (!solutions.ok()) return solutions.status();
    const Clock::time_point checks_started = Clock::now();
    const std::vector<Shared>* shared = nullptr;
    if (at_slot_ && movement_.object_attached) {
      absl::StatusOr<const std::vector<Shared>*> found = SharedFor(*objects_[i], g, grasp, **solutions);
      if (!found.ok()) return found.status();
      shared = *found;
    }
    Approach* recorded = nullptr;
    if (movement_.target == TargetKind::kPrePick) {
      recorded = &(approaches_[{i, g}] = Approach{**solutions, std::vector<bool>((*solutions)->size(), false)});
    }
    if (absl::Status s = CheckSolutions(i, g, grasp, **solutions, shared, approach, recorded); !s.ok()) return s;
    collision_s += SecondsSince(checks_started);
    return absl::OkStatus();
  }

  MovementGoals Result() && { return std::move(result_); }

 private:
  // With the object carried to the slot, a configuration's validity hardly depends on which object it is:
  // objects of one size held by the same grasp index look alike. Each (size, grasp) is checked once with
  // every object's scene copy in place (stricter than any one object's check, which leaves that object's
  // copy out); a configuration that passes is valid for all of them, and one blocked by something other
  // than those copies (the table, the human, the robot itself) is invalid for all of them. Only the rest,
  // blocked by a candidate's copy, is checked object by object.
  enum class Shared : std::uint8_t { kValid, kInvalid, kPerObject };
  struct SharedCheck {
    Eigen::Isometry3d object_in_tcp;  // the hold it assumed
    std::vector<Shared> validity;     // per IK solution of the grasp's slot pose
  };

  // The IK solutions of the movement's goal pose with `grasp`: at the slot, solved once per grasp index
  // for all objects (the pose depends on the slot and the grasp index only); after the grasp, the
  // approach's (and `approach` set to it); else solved into `own`.
  absl::StatusOr<const std::vector<std::vector<double>>*> SolutionsOf(std::size_t i, std::size_t g, const Grasp& grasp,
                                                                      std::vector<std::vector<double>>& own,
                                                                      const Approach*& approach, double& ik_s) {
    const std::vector<std::vector<double>>* solutions = nullptr;
    if (const auto it = slot_solutions_.find(g); at_slot_ && it != slot_solutions_.end()) solutions = &it->second;
    if (movement_.target == TargetKind::kPostGrasp) {
      if (const auto it = approaches_.find({i, g}); it != approaches_.end()) {
        approach = &it->second;
        solutions = &approach->solutions;
      }
    }
    if (solutions != nullptr) return solutions;
    const Clock::time_point ik_started = Clock::now();
    absl::StatusOr<robot::IkResult> solved =
        ik_.Solve(base_inverse_ * TargetPose(movement_.target, grasp, action_.approach_offset_m), ik_options_);
    ik_s += SecondsSince(ik_started);
    if (!solved.ok()) return solved.status();
    return at_slot_ ? &(slot_solutions_[g] = std::move(solved->solutions)) : &(own = std::move(solved->solutions));
  }

  // The shared check of `object`'s size held by grasp index g, made on first use; nullptr when `object` is
  // held otherwise than that check assumed (it is then checked on its own).
  absl::StatusOr<const std::vector<Shared>*> SharedFor(const model::Object& object, std::size_t g, const Grasp& grasp,
                                                       const std::vector<std::vector<double>>& solutions) {
    const auto key = std::make_tuple(object.size.x, object.size.y, object.size.z, g);
    if (const auto it = shared_validity_.find(key); it != shared_validity_.end()) {
      return it->second.object_in_tcp.isApprox(grasp.object_in_tcp, 1e-12) ? &it->second.validity : nullptr;
    }
    checker_.Detach();
    if (absl::Status s = checker_.SetAllowedObjects({}); !s.ok()) return s;
    if (absl::Status s = checker_.SetMarginExempt(slot_contacts_); !s.ok()) return s;
    collision::AttachedObject carried = CarriedObject(object, grasp);
    carried.id = kSharedCarriedId;  // no scene object's: every candidate's copy stays in the check
    if (absl::Status s = checker_.Attach(carried); !s.ok()) return s;
    std::vector<Shared> validity;
    validity.reserve(solutions.size());
    for (const std::vector<double>& q : solutions) {
      const std::optional<collision::Contact> contact = checker_.FirstContact(q);
      if (!contact) {
        validity.push_back(Shared::kValid);
      } else {
        const bool candidate_copy = candidate_ids_.count(ObjectTouched(*contact)) > 0;
        validity.push_back(candidate_copy ? Shared::kPerObject : Shared::kInvalid);
      }
    }
    return &(shared_validity_[key] = SharedCheck{grasp.object_in_tcp, std::move(validity)}).validity;
  }

  // The valid configurations among `solutions` become goals of pair (i, g), checked unless the shared
  // check or the approach settles them; after a witness (GoalChecks::kWitness) the rest are taken
  // unchecked. `recorded`, on the pre-pick movement, keeps which ones are blocked for good.
  absl::Status CheckSolutions(std::size_t i, std::size_t g, const Grasp& grasp,
                              const std::vector<std::vector<double>>& solutions, const std::vector<Shared>* shared,
                              const Approach* approach, Approach* recorded) {
    const model::Object& object = *objects_[i];
    bool prepared = false;
    // IK solutions come sorted and distinct per pose, and objects and grasps in order: goals stay sorted.
    bool witnessed = false;  // a valid goal of this pair found (GoalChecks::kWitness)
    for (std::size_t k = 0; k < solutions.size(); ++k) {
      const std::vector<double>& q = solutions[k];
      bool valid = false;
      if (witnessed && (shared == nullptr || (*shared)[k] == Shared::kPerObject) &&
          (approach == nullptr || !approach->blocked_for_good[k])) {
        result_.goals.push_back({object.id, static_cast<int>(g), q, /*checked=*/false});
        continue;
      }
      if (shared != nullptr && (*shared)[k] != Shared::kPerObject) {
        valid = (*shared)[k] == Shared::kValid;
      } else if (approach != nullptr && approach->blocked_for_good[k]) {
        valid = false;
      } else {
        if (!prepared) {
          const std::vector<std::string> exempt =
              at_slot_ ? slot_contacts_ : GoalExempt(scene_, slot_, movement_, object);
          if (absl::Status s = PrepareChecker(movement_, object, grasp, exempt, checker_); !s.ok()) return s;
          prepared = true;
        }
        if (recorded != nullptr) {
          const std::optional<collision::Contact> contact = checker_.FirstContact(q);
          valid = !contact.has_value();
          recorded->blocked_for_good[k] = contact && ObjectTouched(*contact) != object.id;
        } else {
          valid = checker_.IsValid(q);
        }
      }
      if (valid) {
        result_.goals.push_back({object.id, static_cast<int>(g), q});
        witnessed = options_.checks == GoalChecks::kWitness;
      }
    }
    return absl::OkStatus();
  }

  const model::Scene& scene_;
  const model::Slot& slot_;
  const Movement& movement_;
  const ActionModel& action_;
  const std::vector<const model::Object*>& objects_;
  const std::vector<ObjectGrasps>& grasps_;
  Approaches& approaches_;
  const robot::InverseKinematics& ik_;
  collision::CollisionChecker& checker_;
  const GoalGenerationOptions& options_;
  const Eigen::Isometry3d base_inverse_;
  const bool at_slot_;
  robot::IkOptions ik_options_;
  MovementGoals result_;
  std::map<std::size_t, std::vector<std::vector<double>>> slot_solutions_;  // by grasp index
  std::map<std::tuple<double, double, double, std::size_t>, SharedCheck> shared_validity_;
  std::vector<std::string> slot_contacts_;
  std::set<std::string> candidate_ids_;
};

// `alive`: the (object, grasp) pairs with goals in every earlier movement (nullptr: all, the first); no
// other pair survives KeepCompletePairs, so none is solved or checked.
absl::StatusOr<MovementGoals> GoalsOfMovement(
    const model::Scene& scene, const model::Slot& slot, const Movement& movement, const ActionModel& action,
    const std::vector<const model::Object*>& objects, const std::vector<ObjectGrasps>& grasps,
    const std::set<std::pair<std::string, int>>* alive, Approaches& approaches, const robot::InverseKinematics& ik,
    collision::CollisionChecker& checker, const GoalGenerationOptions& options, const Termination& termination,
    double& ik_s, double& collision_s) {
  MovementGoalSearch search(scene, slot, movement, action, objects, grasps, approaches, ik, checker, options);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    for (std::size_t g = 0; g < grasps[i].grasps.size(); ++g) {
      if (termination.Cancelled()) return absl::CancelledError("goal generation cancelled");
      if (termination.Expired()) return absl::DeadlineExceededError("goal generation ran out of time");
      if (alive != nullptr && !alive->count({objects[i]->id, static_cast<int>(g)})) continue;
      if (absl::Status s = search.AddPair(i, g, ik_s, collision_s); !s.ok()) return s;
    }
  }
  return std::move(search).Result();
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
  std::optional<std::set<std::pair<std::string, int>>> alive;
  Approaches approaches;
  for (const Movement& movement : action.movements) {
    if (movement.kind != MovementKind::kMove) continue;
    absl::StatusOr<MovementGoals> goals = GoalsOfMovement(scene, *slot, movement, action, *objects, result.objects,
                                                          alive ? &*alive : nullptr, approaches, ik, checker, options,
                                                          termination,
                                                          result.ik_s, result.collision_s);
    if (!goals.ok()) {
      status = goals.status();
      break;
    }
    if (goals->goals.empty()) {
      status = absl::FailedPreconditionError(
          StrCat("no collision-free configuration for movement ", movement.name, " of any object"));
      break;
    }
    std::set<std::pair<std::string, int>> reached;
    for (const Goal& goal : goals->goals) reached.insert({goal.object_id, goal.grasp_index});
    alive = std::move(reached);
    result.movements.push_back(*std::move(goals));
  }
  checker.Detach();
  (void)checker.SetAllowedObjects({});  // empty lists: cannot fail
  (void)checker.SetMarginExempt({});
  if (!status.ok()) return status;
  if (absl::Status s = KeepCompletePairs(result.movements); !s.ok()) return s;
  for (MovementGoals& movement : result.movements) {
    movement.goals = RoundRobin(std::move(movement.goals), options.max_goals_per_movement);
  }
  return result;
}

GoalChecker::GoalChecker(const model::Scene& scene, const model::Slot& slot, const ActionGoals& goals,
                         collision::CollisionChecker& checker)
    : scene_(scene), slot_(slot), goals_(goals), checker_(checker) {}

absl::StatusOr<bool> GoalChecker::IsValid(const Movement& movement, const Goal& goal) {
  if (goal.checked) return true;
  if (prepared_movement_ != &movement || prepared_object_ != goal.object_id || prepared_grasp_ != goal.grasp_index) {
    const auto object = std::find_if(scene_.objects.begin(), scene_.objects.end(),
                                     [&](const model::Object& o) { return o.id == goal.object_id; });
    const auto grasps = std::find_if(goals_.objects.begin(), goals_.objects.end(),
                                     [&](const ObjectGrasps& o) { return o.object_id == goal.object_id; });
    if (object == scene_.objects.end() || grasps == goals_.objects.end()) {
      return absl::NotFoundError(StrCat("goal of object ", goal.object_id, ": not among the action's objects"));
    }
    if (goal.grasp_index < 0 || goal.grasp_index >= static_cast<int>(grasps->grasps.size())) {
      return absl::NotFoundError(StrCat("goal of object ", goal.object_id, ": grasp ", goal.grasp_index, " unknown"));
    }
    prepared_movement_ = nullptr;  // until prepared
    const std::vector<std::string> exempt = GoalExempt(scene_, slot_, movement, *object);
    if (absl::Status s = PrepareChecker(movement, *object, grasps->grasps[goal.grasp_index], exempt, checker_); !s.ok()) {
      return s;
    }
    prepared_movement_ = &movement;
    prepared_object_ = goal.object_id;
    prepared_grasp_ = goal.grasp_index;
  }
  return checker_.IsValid(goal.q);
}

}  // namespace tandem::action
