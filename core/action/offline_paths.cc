#include "core/action/offline_paths.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>

#include "core/action/goal_generation.h"
#include "core/collision/collision_checker.h"
#include "core/common/stopwatch.h"
#include "core/common/str_cat.h"
#include "core/model/eigen_pose.h"
#include "core/motion/joint_metric.h"

namespace tandem::action {
namespace {

using Clock = std::chrono::steady_clock;

// The goal of `goals` nearest to `from` whose object and grasp `accept` takes; nullopt when there is none.
template <typename Accept>
std::optional<Goal> Nearest(const std::vector<Goal>& goals, const std::vector<double>& from,
                            const motion::JointMetric& metric, Accept accept) {
  std::optional<Goal> best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const Goal& goal : goals) {
    if (!accept(goal)) continue;
    const double d = metric.Distance(from, goal.q);
    if (d < best_distance) {
      best_distance = d;
      best = goal;
    }
  }
  return best;
}

const std::vector<Goal>* GoalsOf(const ActionGoals& goals, TargetKind target) {
  for (const MovementGoals& movement : goals.movements) {
    if (movement.target == target) return &movement.goals;
  }
  return nullptr;
}

bool Fits(const model::Object& object, const model::Slot& slot, const std::vector<model::Tags>& only) {
  if (object.state != model::ObjectState::kFree || !model::HasAllTags(object.tags, slot.required_tags)) return false;
  return only.empty() || std::any_of(only.begin(), only.end(), [&](const model::Tags& t) { return model::HasAllTags(object.tags, t); });
}

bool Filled(const model::Scene& scene, const model::Slot& slot) {
  return std::any_of(scene.objects.begin(), scene.objects.end(), [&](const model::Object& o) {
    return o.state == model::ObjectState::kPlaced && model::Distance(o.pose.position, slot.pose.position) < 1e-3;
  });
}

// What the gripper holds and may touch on a movement, as the online planner sets it up.
struct Setup {
  std::optional<collision::AttachedObject> carried;
  int carried_grasp = -1;
  std::vector<std::string> allowed;
  std::vector<std::string> exempt;
};

// A cube's key points: the approach, grasp and retreat nearest one after another from home, in the grasp
// the approach chose, and the slots it fits that have a key point for that grasp.
struct Cube {
  const model::Object* object = nullptr;
  int grasp = 0;
  Grasp hold;
  std::vector<std::vector<double>> approach_grasp_retreat;  // pre_pick, pick, post_grasp
  std::vector<std::string> slots;
};

// A slot's key points for cubes arriving in one grasp.
struct SlotPoint {
  const model::Slot* slot = nullptr;
  int grasp = 0;
  const Cube* example = nullptr;                            // a cube arriving in that grasp
  std::vector<std::vector<double>> approach_place_retreat;  // pre_place, place, post_place
};

constexpr TargetKind kPickSide[] = {TargetKind::kPrePick, TargetKind::kPick, TargetKind::kPostGrasp};
constexpr TargetKind kPlaceSide[] = {TargetKind::kPrePlace, TargetKind::kPlace, TargetKind::kPostPlace};

// The key points of every cube and slot, found slot by slot (each slot's goal generation gives the goals
// of every cube that fits it), and stored in the cache as they are found.
class KeyPoints {
 public:
  KeyPoints(PathCache& cache, const model::Scene& scene, const std::vector<double>& home,
            const motion::JointMetric& metric)
      : cache_(cache), scene_(scene), home_(home), metric_(metric) {}

  absl::Status Find(const robot::InverseKinematics& ik, const ActionModel& action, const OfflinePhaseOptions& options,
                    collision::CollisionChecker& checker, const Termination& termination) {
    GoalGenerationOptions goal_options;
    goal_options.turn_copies = robot::TurnCopies::kNearest;
    goal_options.seed = home_;
    for (const model::Slot& slot : scene_.slots) {
      if (Filled(scene_, slot)) continue;
      ObjectSelector selector;
      selector.tags = slot.required_tags;
      for (const model::Object& o : scene_.objects) {
        if (model::HasAllTags(o.tags, slot.required_tags) && !Fits(o, slot, options.tags))
          selector.excluded_ids.insert(o.id);
      }
      auto goals = GenerateGoals(scene_, action, selector, slot.label, ik, checker, goal_options, termination);
      if (!goals.ok()) {
        if (absl::IsCancelled(goals.status()) || absl::IsDeadlineExceeded(goals.status())) return goals.status();
        continue;  // no cube reaches this slot (none fits, or none has goals): nothing to store for it
      }
      for (const ObjectGrasps& object : goals->objects) {
        const Cube* cube = CubeOf(object, *goals);
        if (cube != nullptr) slot_grasps_[{slot.label, cube->grasp}].push_back(object.object_id);
      }
      AddSlotPoints(slot, *goals);
    }
    return absl::OkStatus();
  }

  const std::map<std::string, Cube>& cubes() const { return cubes_; }
  const std::vector<SlotPoint>& slot_points() const { return slot_points_; }

 private:
  // The cube's key points, found the first time a slot's goals hold them; nullptr when it has none.
  const Cube* CubeOf(const ObjectGrasps& object, const ActionGoals& goals) {
    auto [it, added] = cubes_.try_emplace(object.object_id);
    Cube& cube = it->second;
    if (!added) return &cube;
    cube.object = model::FindObject(scene_, object.object_id);
    std::vector<double> previous = home_;
    for (const TargetKind target : kPickSide) {
      const std::vector<Goal>* target_goals = GoalsOf(goals, target);
      if (target_goals == nullptr) break;
      const bool first = target == TargetKind::kPrePick;
      auto key = Nearest(*target_goals, previous, metric_, [&](const Goal& g) {
        return g.object_id == object.object_id && (first || g.grasp_index == cube.grasp);
      });
      if (!key) break;
      if (first) cube.grasp = key->grasp_index;
      cube.approach_grasp_retreat.push_back(key->q);
      previous = key->q;
    }
    if (cube.approach_grasp_retreat.size() != 3) {
      cubes_.erase(it);
      return nullptr;
    }
    cube.hold = object.grasps[cube.grasp];
    for (size_t k = 0; k < 3; ++k) {
      cache_.SetKey({kPickSide[k], cube.object->id, "", -1}, {cube.approach_grasp_retreat[k], cube.grasp});
    }
    return &cube;
  }

  // The slot's key points for each grasp its cubes arrive in.
  void AddSlotPoints(const model::Slot& slot, const ActionGoals& goals) {
    for (auto& [key, ids] : slot_grasps_) {
      if (key.first != slot.label) continue;
      SlotPoint point{&slot, key.second, &cubes_.at(ids.front()), {}};
      std::vector<double> previous = home_;
      for (const TargetKind target : kPlaceSide) {
        const std::vector<Goal>* target_goals = GoalsOf(goals, target);
        if (target_goals == nullptr) break;
        auto found =
            Nearest(*target_goals, previous, metric_, [&](const Goal& g) { return g.grasp_index == point.grasp; });
        if (!found) break;
        point.approach_place_retreat.push_back(found->q);
        previous = found->q;
      }
      if (point.approach_place_retreat.size() != 3) continue;
      for (size_t k = 0; k < 3; ++k) {
        cache_.SetKey({kPlaceSide[k], "", slot.label, point.grasp}, {point.approach_place_retreat[k], point.grasp});
      }
      for (const std::string& id : ids) cubes_.at(id).slots.push_back(slot.label);
      slot_points_.push_back(std::move(point));
    }
  }

  PathCache& cache_;
  const model::Scene& scene_;
  const std::vector<double>& home_;
  const motion::JointMetric& metric_;
  std::map<std::string, Cube> cubes_;
  std::vector<SlotPoint> slot_points_;
  std::map<std::pair<std::string, int>, std::vector<std::string>> slot_grasps_;  // (slot, grasp) -> cubes
};

// A path to plan, with the set-up the online planner gives that movement.
struct Planned {
  std::vector<double> from, to;
  Setup setup;
};

// Every path between key points a pick-and-place can take: home to each approach and down, up with the
// cube to each slot it fits, down and up there, and back to every cube's approach and home.
std::vector<Planned> PathsBetween(const model::Scene& scene, const std::vector<double>& home, const KeyPoints& keys) {
  std::vector<Planned> paths;
  auto add = [&](const std::vector<double>& from, const std::vector<double>& to, Setup setup) {
    paths.push_back({from, to, std::move(setup)});
  };
  auto carried = [](const Cube& cube) {
    Setup s;
    s.carried = CarriedObject(*cube.object, cube.hold);
    s.carried_grasp = cube.grasp;
    return s;
  };
  std::map<std::string, const SlotPoint*> point_of;  // (slot label + grasp) -> point
  for (const SlotPoint& point : keys.slot_points()) point_of[StrCat(point.slot->label, "#", point.grasp)] = &point;
  for (const auto& [id, cube] : keys.cubes()) {
    const auto& q = cube.approach_grasp_retreat;
    const std::vector<std::string> contacts = PickExempt(scene, *cube.object);
    add(home, q[0], {});
    add(q[0], q[1], {std::nullopt, -1, {id}, contacts});
    Setup lifting = carried(cube);
    lifting.exempt = contacts;
    add(q[1], q[2], lifting);
    for (const std::string& label : cube.slots) {
      add(q[2], point_of.at(StrCat(label, "#", cube.grasp))->approach_place_retreat[0], carried(cube));
    }
  }
  for (const SlotPoint& point : keys.slot_points()) {
    const auto& q = point.approach_place_retreat;
    const model::Object& example = *point.example->object;
    const std::vector<std::string> contacts = PlaceExempt(scene, *point.slot, example);
    Setup placing = carried(*point.example);
    placing.exempt = contacts;
    add(q[0], q[1], placing);
    add(q[1], q[2], {std::nullopt, -1, {}, contacts});
    for (const auto& [id, cube] : keys.cubes()) add(q[2], cube.approach_grasp_retreat[0], {});
    add(q[2], home, {});
  }
  return paths;
}

// Plans the paths the cache does not hold yet, counting them in `report`. Stopped, it still counts what
// it planned: the next call goes on from there.
absl::Status PlanPaths(PathCache& cache, const std::vector<Planned>& paths, const OfflinePhaseOptions& options,
                       collision::CollisionChecker& checker, const Termination& termination,
                       OfflinePhaseReport& report) {
  auto stop = [&](absl::Status status) {
    cache.CountOfflinePhase(report.planned, report.failures, report.planning_time_s);
    return status;
  };
  const auto cancelled = [&] {
    return absl::CancelledError(
        StrCat("offline phase cancelled after ", report.planned, " of ", report.paths, " paths"));
  };
  const auto out_of_time = [&] {
    return absl::DeadlineExceededError(StrCat("the offline phase ran out of time after planning ", report.planned,
                                              " of ", report.paths, " paths; call again to go on"));
  };
  for (const Planned& path : paths) {
    PathQuery query{path.from, path.to, path.setup.carried, path.setup.carried_grasp, path.setup.allowed, options.safety,
                    path.setup.exempt};
    if (cache.Contains(query)) continue;
    if (termination.Cancelled()) return stop(cancelled());
    if (termination.Expired()) return stop(out_of_time());
    checker.Detach();
    if (auto s = checker.SetAllowedObjects(query.allowed_objects); !s.ok()) return s;
    if (auto s = checker.SetMarginExempt(query.margin_exempt); !s.ok()) return s;
    if (query.carried) {
      if (auto s = checker.Attach(*query.carried); !s.ok()) return s;
    }
    auto planned = motion::PlanToGoalSet(checker, query.from, {query.to}, options.movement,
                                         termination.Within(options.movement_budget_s));
    if (!planned.ok()) return stop(planned.status());
    if (planned->status == motion::MovementStatus::kCancelled) return stop(cancelled());
    if (planned->status == motion::MovementStatus::kTimeout && termination.Expired()) return stop(out_of_time());
    ++report.planned;
    report.planning_time_s += planned->planning_time_s;
    if (planned->status == motion::MovementStatus::kExactSolution) {
      report.straight += planned->waypoints.size() == 2;
      cache.Store(query, *std::move(planned));
    } else {
      ++report.failures;
    }
  }
  cache.CountOfflinePhase(report.planned, report.failures, report.planning_time_s);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<OfflinePhaseReport> PrecomputePaths(PathCache& cache, const model::Scene& scene,
                                                   const robot::InverseKinematics& ik, const ActionModel& action,
                                                   const std::vector<double>& home, const OfflinePhaseOptions& options,
                                                   const Termination& termination) {
  const Clock::time_point started = Clock::now();
  if (!(options.movement_budget_s > 0.0) || !std::isfinite(options.movement_budget_s)) {
    return absl::InvalidArgumentError(StrCat("movement_budget_s: ", options.movement_budget_s, " must be > 0 s"));
  }
  const auto& joints = cache.world()->robot().joints();
  if (home.size() != joints.size()) {
    return absl::InvalidArgumentError(StrCat("home: ", home.size(), " positions for ", joints.size(), " joints"));
  }
  // One phase at a time on a cache; a caller waiting for another's keeps to its own termination.
  std::unique_lock offline(cache.offline_mutex(), std::defer_lock);
  while (!offline.try_lock()) {
    if (termination.Cancelled()) return absl::CancelledError("offline phase cancelled while another ran");
    if (termination.Expired()) return absl::DeadlineExceededError("ran out of time waiting for another offline phase");
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  OfflinePhaseReport report;
  if (cache.complete()) return report;

  const motion::JointMetric metric(joints, options.movement.prismatic_weight);
  collision::CollisionChecker checker(cache.world(), options.safety);
  KeyPoints keys(cache, scene, home, metric);
  if (absl::Status s = keys.Find(ik, action, options, checker, termination); !s.ok()) return s;
  report.cubes = static_cast<int>(keys.cubes().size());
  report.slot_points = static_cast<int>(keys.slot_points().size());
  const std::vector<Planned> paths = PathsBetween(scene, home, keys);
  report.paths = static_cast<int>(paths.size());
  if (absl::Status s = PlanPaths(cache, paths, options, checker, termination, report); !s.ok()) return s;
  cache.MarkComplete();
  report.time_s = SecondsSince(started);
  return report;
}

}  // namespace tandem::action
