#include "core/action/action_planner.h"

#include "core/common/enum_names.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <tuple>
#include <utility>

#include "core/action/cost_to_go.h"
#include "core/collision/collision_checker.h"
#include "core/collision/motion_validator.h"
#include "core/common/stopwatch.h"
#include "core/common/str_cat.h"
#include "core/model/eigen_pose.h"
#include "core/motion/joint_metric.h"

namespace tandem::action {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

absl::Status MovementFailed(const std::string& movement, const motion::MovementResult& result) {
  const std::string what = StrCat("movement ", movement, ": ", motion::ToString(result.status), " after ",
                                  result.planning_time_s, " s over ", result.goals_considered, " goals");
  switch (result.status) {
    case motion::MovementStatus::kTimeout:
      return absl::DeadlineExceededError(what);
    case motion::MovementStatus::kCancelled:
      return absl::CancelledError(what);
    default:
      return absl::FailedPreconditionError(what);
  }
}

// A cancellation at the call's deadline is the deadline's (Termination::CancelledByDeadline).
absl::Status ByDeadline(absl::Status status, const Termination& termination) {
  if (absl::IsCancelled(status) && termination.CancelledByDeadline()) {
    return absl::DeadlineExceededError(StrCat("ran out of the call's deadline: ", status.message()));
  }
  return status;
}

std::vector<double> AccelerationLimits(const std::vector<robot::Joint>& joints, const std::vector<double>& given) {
  if (!given.empty()) return given;
  std::vector<double> limits;
  for (const auto& joint : joints) limits.push_back(joint.type == robot::JointType::kPrismatic ? 1.0 : 3.0);
  return limits;
}

// The outcome of planning one movement: a path (or the planner's failure) and which goal it reached.
struct MovementChoice {
  motion::MovementResult result;
  size_t goal = 0;  // index into the movement's goals
  int goal_count = 0;
  PathSource source = PathSource::kPlanned;
  std::optional<Goal> key_goal;  // kPrecomputed: the key point reached, instead of goals[goal]
};

// Everything a movement's strategy needs besides the goals.
struct MovementContext {
  collision::CollisionChecker& checker;
  const motion::JointMetric& metric;
  const ActionPlanningOptions& options;
  const std::vector<double>& current;
  const std::vector<Goal>& goals;
  const std::vector<size_t>& candidates;  // indices into goals the movement may end at
  const Termination& termination;         // the call's
};

// Plans to `configurations` within `budget_s` (and the call's termination) and `iteration_share` of its cap.
absl::StatusOr<motion::MovementResult> PlanToConfigurations(const MovementContext& c,
                                                            const std::vector<std::vector<double>>& configurations,
                                                            const motion::MovementPlanningOptions& options,
                                                            double budget_s, int iteration_share = 1) {
  Termination movement = c.termination.Within(budget_s);
  if (movement.max_iterations != std::numeric_limits<std::int64_t>::max()) {
    movement.max_iterations = std::max<std::int64_t>(1, movement.max_iterations / iteration_share);
  }
  return motion::PlanToGoalSet(c.checker, c.current, configurations, options, movement);
}

// Plans to the goals `targets` (indices into c.goals), as PlanToConfigurations.
absl::StatusOr<MovementChoice> PlanTo(const MovementContext& c, const std::vector<size_t>& targets,
                                      const motion::MovementPlanningOptions& options, double budget_s,
                                      int iteration_share = 1) {
  std::vector<std::vector<double>> configurations;
  for (size_t i : targets) configurations.push_back(c.goals[i].q);
  auto result = PlanToConfigurations(c, configurations, options, budget_s, iteration_share);
  if (!result.ok()) return result.status();
  MovementChoice choice;
  choice.goal_count = static_cast<int>(targets.size());
  if (result->status == motion::MovementStatus::kExactSolution) choice.goal = targets[result->goal_index];
  choice.result = *std::move(result);
  return choice;
}

// `candidates` (indices into `goals`), closest to `current` in joint space first, ties in their order.
std::vector<size_t> ByDistance(const motion::JointMetric& metric, const std::vector<double>& current,
                               const std::vector<Goal>& goals, const std::vector<size_t>& candidates) {
  std::vector<std::pair<double, size_t>> by_distance;
  for (size_t i : candidates) by_distance.push_back({metric.Distance(current, goals[i].q), i});
  std::stable_sort(by_distance.begin(), by_distance.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<size_t> order;
  for (const auto& entry : by_distance) order.push_back(entry.second);
  return order;
}

// The planner's options for a movement's search number `attempt` (from 0): the last of several is a
// feasibility search (RRT-Connect). It is reached only when the optimizing searches before it found no path
// in their budget, or none that they could finish improving; RRT* then mostly misses a detour around a
// post that RRT-Connect's two trees find in a fraction of the time. Without it single-goal gave up such a
// movement, and multi-goal took the straight segment to a far goal, several times longer than the detour.
motion::MovementPlanningOptions AttemptOptions(const ActionPlanningOptions& options, int attempt) {
  motion::MovementPlanningOptions movement = options.movement;
  if (attempt > 0 && attempt == options.attempts_per_movement - 1) movement.search = motion::SearchKind::kFeasible;
  return movement;
}

// The candidates, closest to the current configuration first: kPrecomputed's fallback order.
std::vector<size_t> NearestFirst(const MovementContext& c) { return ByDistance(c.metric, c.current, c.goals, c.candidates); }

// `candidates` in the paper's single-goal order, "the closest goal to the current robot position": by the
// Cartesian distance of their object's centre from the tool at `current` (the cube a user points the robot
// at), then by the angle between the grasp's tool orientation and the tool's (of grasps that differ in yaw
// only, the one a user would give), then closest to `current` in joint space (the IK solution a solver
// seeded at `current` converges to). Ties in their order.
std::vector<size_t> CartesianNearestFirst(const model::Scene& scene, const ActionGoals& action_goals,
                                          const robot::Kinematics& kinematics, const motion::JointMetric& metric,
                                          const std::vector<double>& current, const std::vector<Goal>& goals,
                                          const std::vector<size_t>& candidates) {
  const Eigen::Isometry3d tool = model::ToIsometry(scene.robot_base) * kinematics.TipPose(current);
  std::map<std::string, double> object_distance;
  std::map<std::pair<std::string, int>, double> grasp_angle;
  for (size_t i : candidates) {
    const Goal& goal = goals[i];
    if (!object_distance.count(goal.object_id)) {
      const model::Object* object = model::FindObject(scene, goal.object_id);
      object_distance[goal.object_id] =
          object == nullptr ? kInfinity : (model::ToIsometry(object->pose).translation() - tool.translation()).norm();
    }
    const auto key = std::pair{goal.object_id, goal.grasp_index};
    if (grasp_angle.count(key)) continue;
    double angle = kInfinity;
    for (const ObjectGrasps& object : action_goals.objects) {
      if (object.object_id != goal.object_id || goal.grasp_index >= static_cast<int>(object.grasps.size())) continue;
      const Eigen::Matrix3d grasp = object.grasps[goal.grasp_index].tcp_pose.linear();
      angle = Eigen::AngleAxisd(tool.linear().transpose() * grasp).angle();
    }
    grasp_angle[key] = angle;
  }
  struct Ranked {
    double object_distance;
    double grasp_angle;
    double joint_distance;
    size_t index;
  };
  std::vector<Ranked> ranked;
  for (size_t i : candidates) {
    const Goal& goal = goals[i];
    ranked.push_back({object_distance[goal.object_id], grasp_angle[{goal.object_id, goal.grasp_index}],
                      metric.Distance(current, goal.q), i});
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const Ranked& a, const Ranked& b) {
    return std::tie(a.object_distance, a.grasp_angle, a.joint_distance) <
           std::tie(b.object_distance, b.grasp_angle, b.joint_distance);
  });
  std::vector<size_t> order;
  for (const Ranked& r : ranked) order.push_back(r.index);
  return order;
}

// kSingleGoal and kJointNearestGoal: the first candidate of `order`; when the planner fails on it (no path
// within the budget), the next, up to attempts_per_movement goals, each with the full budget, as a user of
// a single-goal planner would retry rather than give up the task.
absl::StatusOr<MovementChoice> PlanSingleGoal(const MovementContext& c, const std::vector<size_t>& order) {
  double total_time = 0.0;
  absl::StatusOr<MovementChoice> choice;
  for (int attempt = 0; attempt < c.options.attempts_per_movement && attempt < static_cast<int>(order.size()); ++attempt) {
    choice = PlanTo(c, {order[attempt]}, AttemptOptions(c.options, attempt), c.options.movement_budget_s);
    if (!choice.ok()) return choice;
    total_time += choice->result.planning_time_s;
    const motion::MovementStatus status = choice->result.status;
    if (status == motion::MovementStatus::kExactSolution || status == motion::MovementStatus::kCancelled ||
        status == motion::MovementStatus::kInvalidStart) {
      break;
    }
  }
  choice->result.planning_time_s = total_time;
  return choice;
}

// kMultiGoal: the whole candidate set. When the planner's time ran out on the nearest goal (its first
// search, which may be out of reach) before it had a path, or before it searched the rest, the set again
// without that goal, up to attempts_per_movement searches, as single-goal tries its next goal; the best
// path of all of them. Without that, a blocked nearest goal left only the straight path to some far goal.
absl::StatusOr<MovementChoice> PlanMultiGoal(const MovementContext& c) {
  std::vector<size_t> targets = c.candidates;
  double total_time = 0.0;
  std::optional<MovementChoice> best;
  absl::StatusOr<MovementChoice> choice;
  for (int attempt = 0; attempt < c.options.attempts_per_movement && !targets.empty(); ++attempt) {
    choice = PlanTo(c, targets, AttemptOptions(c.options, attempt), c.options.movement_budget_s);
    if (!choice.ok()) return choice;
    total_time += choice->result.planning_time_s;
    const motion::MovementStatus status = choice->result.status;
    if (status == motion::MovementStatus::kExactSolution && (!best || choice->result.cost < best->result.cost)) {
      best = *choice;
    }
    const bool again = status == motion::MovementStatus::kTimeout || status == motion::MovementStatus::kNoSolution ||
                       (status == motion::MovementStatus::kExactSolution && choice->result.cut_short);
    if (!again) break;
    const auto nearest = std::min_element(targets.begin(), targets.end(), [&](size_t a, size_t b) {
      return c.metric.Distance(c.current, c.goals[a].q) < c.metric.Distance(c.current, c.goals[b].q);
    });
    targets.erase(nearest);
  }
  if (best && choice->result.status != motion::MovementStatus::kCancelled) choice = *std::move(best);
  choice->result.planning_time_s = total_time;
  choice->goal_count = static_cast<int>(c.candidates.size());
  return choice;
}

// Whether the straight segments between `waypoints` are collision-free at `resolution`.
bool PolylineCollisionFree(const std::vector<std::vector<double>>& waypoints, collision::CollisionChecker& checker,
                           double resolution, double prismatic_weight) {
  collision::MotionValidator validator(checker, {.resolution = resolution, .prismatic_weight = prismatic_weight});
  for (size_t i = 1; i < waypoints.size(); ++i) {
    if (!validator.Check(waypoints[i - 1], waypoints[i]).valid) return false;
  }
  return true;
}

// kPrecomputed's key points for a movement to `target`: at a cube, one per candidate object, in the grasp
// its key configuration holds it by (a candidate too); at the slot, the one of the grasp chosen.
std::vector<Goal> KeyGoals(const MovementContext& c, const PathCache& cache, TargetKind target,
                           const std::string& slot_label, int chosen_grasp) {
  std::vector<Goal> keys;
  const bool at_slot = target == TargetKind::kPrePlace || target == TargetKind::kPlace || target == TargetKind::kPostPlace;
  if (at_slot) {
    if (auto key = cache.Key({target, "", slot_label, chosen_grasp})) {
      const std::string& object = c.goals[c.candidates.front()].object_id;
      keys.push_back({object, chosen_grasp, key->q});
    }
    return keys;
  }
  std::set<std::pair<std::string, int>> candidates;
  for (size_t i : c.candidates) candidates.insert({c.goals[i].object_id, c.goals[i].grasp_index});
  std::set<std::string> objects;
  for (const auto& [object, grasp] : candidates) objects.insert(object);
  for (const std::string& object : objects) {
    auto key = cache.Key({target, object, "", -1});
    if (key && candidates.count({object, key->grasp})) keys.push_back({object, key->grasp, key->q});
  }
  return keys;
}

// kPrecomputed: the nearest key point, and the path stored to it from here, re-checked in the current world.
// Planned online instead when none was stored (a miss: this is no key point, or the offline phase found no
// path), when the stored one now collides (a fallback), and as kJointNearestGoal over the current goals
// when the key point itself is now blocked.
absl::StatusOr<MovementChoice> PlanPrecomputed(const MovementContext& c, const PathQuery& query_base, TargetKind target,
                                               const std::string& slot_label, int chosen_grasp) {
  PathCache& cache = *c.options.path_cache;
  const std::vector<Goal> keys = KeyGoals(c, cache, target, slot_label, chosen_grasp);
  std::optional<Goal> key;
  double nearest = kInfinity;
  for (const Goal& candidate : keys) {
    if (const double d = c.metric.Distance(c.current, candidate.q); d < nearest) {
      nearest = d;
      key = candidate;
    }
  }
  PathSource source = PathSource::kCacheMiss;
  if (key) {
    PathQuery query = query_base;
    query.from = c.current;
    query.to = key->q;
    if (std::optional<motion::MovementResult> stored = cache.Find(query)) {
      if (PolylineCollisionFree(stored->waypoints, c.checker, c.options.movement.resolution,
                                c.options.movement.prismatic_weight)) {
        MovementChoice choice{*std::move(stored), 0, 1, PathSource::kCacheHit, key};
        choice.result.goal_index = 0;
        choice.result.planning_time_s = 0.0;  // planned offline
        return choice;
      }
      cache.CountFallback();
      source = PathSource::kCacheFallback;
    }
    auto online = PlanToConfigurations(c, {key->q}, c.options.movement, c.options.movement_budget_s);
    if (!online.ok()) return online.status();
    if (online->status == motion::MovementStatus::kExactSolution || online->status == motion::MovementStatus::kCancelled) {
      return MovementChoice{*std::move(online), 0, 1, source, key};
    }
  }
  auto single = PlanSingleGoal(c, NearestFirst(c));
  if (single.ok()) single->source = source;
  return single;
}

// kLookahead: the multi-goal choice and up to lookahead_goals candidates by bound, the least planned cost
// plus cost to go; branch and bound, since a candidate whose bound cannot beat the best total is not planned.
absl::StatusOr<MovementChoice> PlanLookahead(const MovementContext& c, const std::vector<double>& cost_to_go) {
  std::vector<size_t> reachable;
  for (size_t i : c.candidates) {
    if (cost_to_go[i] < kInfinity) reachable.push_back(i);
  }
  if (reachable.empty()) {  // no chain: as multi-goal, to fail the same way
    return PlanTo(c, c.candidates, c.options.movement, c.options.movement_budget_s);
  }
  auto greedy = PlanTo(c, reachable, c.options.movement, c.options.movement_budget_s);
  if (!greedy.ok() || greedy->result.status == motion::MovementStatus::kCancelled) return greedy;
  std::optional<MovementChoice> best;
  double best_total = kInfinity;
  if (greedy->result.status == motion::MovementStatus::kExactSolution) {
    best_total = greedy->result.cost + cost_to_go[greedy->goal];
    best = *greedy;
  }
  std::vector<std::pair<double, size_t>> ranked;
  for (size_t i : reachable) ranked.push_back({c.metric.Distance(c.current, c.goals[i].q) + cost_to_go[i], i});
  std::sort(ranked.begin(), ranked.end());
  motion::MovementPlanningOptions each = c.options.movement;
  const double each_budget_s = c.options.movement_budget_s / c.options.lookahead_goals;
  int planned = 0;
  double total_time = greedy->result.planning_time_s;
  for (const auto& [bound, i] : ranked) {
    if (planned >= c.options.lookahead_goals || bound >= best_total * (1.0 - 1e-9)) break;
    if (best && i == best->goal) continue;
    ++planned;
    each.cost_bound = best_total < kInfinity ? std::optional<double>(best_total - cost_to_go[i]) : std::nullopt;
    auto candidate = PlanTo(c, {i}, each, each_budget_s, c.options.lookahead_goals);
    if (!candidate.ok()) return candidate.status();
    total_time += candidate->result.planning_time_s;
    if (candidate->result.status == motion::MovementStatus::kCancelled) return candidate;
    if (candidate->result.status != motion::MovementStatus::kExactSolution) continue;
    const double total = candidate->result.cost + cost_to_go[i];
    if (total < best_total) {
      best_total = total;
      best = *std::move(candidate);
    }
  }
  if (!best) return greedy;  // every plan failed: report the multi-goal attempt's failure
  best->result.planning_time_s = total_time;
  best->goal_count = static_cast<int>(reachable.size());
  return *best;
}

// Whether the chords between consecutive samples, which a controller interpolating them sweeps, are
// collision-free at `resolution`.
bool SamplesCollisionFree(const motion::Trajectory& trajectory, collision::CollisionChecker& checker, double resolution,
                          double prismatic_weight) {
  collision::MotionValidator validator(checker, {.resolution = resolution, .prismatic_weight = prismatic_weight});
  const auto& samples = trajectory.samples;
  for (size_t i = 1; i < samples.size(); ++i) {
    if (!validator.Check(samples[i - 1].positions, samples[i].positions).valid) return false;
  }
  return true;
}

// The time-optimal trajectory along `waypoints`, checked at `check_resolution` in the current world. The
// corner blends leave the validated polyline by up to max_deviation; where that touches something the
// robot stops at the corners instead and follows the polyline. nullopt when that too touches: the
// planner's coarser resolution missed a grazing contact. Without corners to blend (a single segment, or
// no deviation) every chord between samples lies on the polyline, so the polyline is checked instead:
// the same states at the same resolution, without checking each sample twice.
absl::StatusOr<std::optional<motion::Trajectory>> ParametrizeCollisionFree(
    const std::vector<std::vector<double>>& waypoints, motion::TimeParametrizationOptions timing,
    collision::CollisionChecker& checker, double check_resolution, double prismatic_weight) {
  for (const double deviation : {timing.max_deviation, 0.0}) {
    timing.max_deviation = deviation;
    auto trajectory = motion::ParametrizeTimeOptimal(waypoints, timing);
    if (!trajectory.ok()) return trajectory.status();
    const bool on_polyline = waypoints.size() <= 2 || deviation == 0.0;
    const bool free = on_polyline ? PolylineCollisionFree(waypoints, checker, check_resolution, prismatic_weight)
                                  : SamplesCollisionFree(*trajectory, checker, check_resolution, prismatic_weight);
    if (free) return *std::move(trajectory);
    if (on_polyline) break;  // following the polyline is the fallback: nothing else to try
  }
  return std::nullopt;
}

// The goals among `preferred` (indices into `goals`, in the strategy's order of preference) that a movement
// may end at: every checked one, and the unchecked ones (GoalChecks::kWitness) checked in that order until
// `limit` valid goals are found (0: no limit), as many as the movement planner keeps; later unchecked goals
// are dropped. In the goals' order.
absl::StatusOr<std::vector<size_t>> CheckedCandidates(const model::Scene& scene, const model::Slot& slot,
                                                      const ActionGoals& action_goals, const Movement& movement,
                                                      const std::vector<Goal>& goals,
                                                      const std::vector<size_t>& preferred,
                                                      collision::CollisionChecker& checker, int limit,
                                                      const Termination& termination) {
  GoalChecker goal_checker(scene, slot, action_goals, checker);
  std::vector<size_t> kept;
  int valid = 0;
  int checks = 0;
  for (size_t i : preferred) {
    if (!goals[i].checked) {
      if (limit > 0 && valid >= limit) continue;
      // A few milliseconds per 64 checks: polled as often as goal generation polls.
      if (++checks % 64 == 0) {
        if (termination.Cancelled()) return absl::CancelledError("goal checks cancelled");
        if (termination.Expired()) return absl::DeadlineExceededError("goal checks ran out of time");
      }
      absl::StatusOr<bool> free = goal_checker.IsValid(movement, goals[i]);
      if (!free.ok()) return free.status();
      if (!*free) continue;
    }
    ++valid;
    kept.push_back(i);
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

// Approach poses an online strategy tries before it takes one whose way down is blocked.
constexpr int kApproachAttempts = 4;

// Whether from the approach pose `from` a straight segment leads down to one of the 8 goals of `down`
// nearest to it with the same object and grasp, checked under `down`'s conditions (the object allowed at a
// grasp, `exempt` exempt from the margin). Leaves the checker's allowed and exempt lists to the caller.
absl::StatusOr<bool> ApproachClear(collision::CollisionChecker& checker, const ActionPlanningOptions& options,
                                   const Goal& from, const std::vector<Goal>& down_goals, const Movement& down,
                                   const std::vector<std::string>& exempt, const motion::JointMetric& metric) {
  std::vector<std::pair<double, const Goal*>> nearest;
  for (const Goal& goal : down_goals) {
    if (goal.object_id == from.object_id && goal.grasp_index == from.grasp_index) {
      nearest.push_back({metric.Distance(from.q, goal.q), &goal});
    }
  }
  std::sort(nearest.begin(), nearest.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  if (nearest.size() > 8) nearest.resize(8);
  const std::vector<std::string> allowed =
      down.target == TargetKind::kPick ? std::vector<std::string>{from.object_id} : std::vector<std::string>{};
  if (auto s = checker.SetAllowedObjects(allowed); !s.ok()) return s;
  if (auto s = checker.SetMarginExempt(exempt); !s.ok()) return s;
  collision::MotionValidator validator(checker, {.resolution = options.movement.resolution,
                                                 .prismatic_weight = options.movement.prismatic_weight});
  for (const auto& [distance, goal] : nearest) {
    if (validator.Check(from.q, goal->q).valid) return true;
  }
  return nearest.empty();  // nothing to reach: the next movement fails as it would have
}

// The entities the margin does not hold against along `movement`: where it reaches down to the pick, the
// table and the cubes around the object; to the place, those around the slot and the object, placed there
// from the opening of the gripper.
std::vector<std::string> MarginExemptAlong(const Movement& movement, const model::Scene& scene, const model::Slot& slot,
                                           const model::Object& object) {
  if (movement.kind != MovementKind::kMove || !ReachesDown(movement.target, /*at_goal=*/false)) return {};
  const bool at_pick = movement.target == TargetKind::kPick || movement.target == TargetKind::kPostGrasp;
  return at_pick ? PickExempt(scene, object) : PlaceExempt(scene, slot, object);
}

absl::Status ValidateActionOptions(const ActionPlanningOptions& options) {
  if (!(options.movement_budget_s > 0.0) || !std::isfinite(options.movement_budget_s)) {
    return absl::InvalidArgumentError(StrCat("movement_budget_s: ", options.movement_budget_s, " must be > 0 s"));
  }
  if (options.strategy == ActionStrategy::kPrecomputed && options.path_cache == nullptr) {
    return absl::InvalidArgumentError("strategy precomputed needs a path cache");
  }
  if (options.attempts_per_movement < 1) {
    return absl::InvalidArgumentError(StrCat("attempts_per_movement: ", options.attempts_per_movement, " must be >= 1"));
  }
  if (options.lookahead_goals < 1) {
    return absl::InvalidArgumentError(StrCat("lookahead_goals: ", options.lookahead_goals, " must be >= 1"));
  }
  return collision::ValidateSafetyMargin(options.safety);
}

// A start already within the margin of an obstacle or a cube (the robot stopped there, or was moved there
// by hand) must be able to leave: its first movement keeps only clear of those, not the margin.
std::vector<std::string> StartExempt(collision::CollisionChecker& checker, const std::vector<double>& start) {
  std::vector<std::string> exempt;
  if (checker.IsValid(start)) return exempt;
  for (const collision::Contact& contact : checker.Contacts(start)) {
    if (contact.other.kind == collision::EntityKind::kObstacle ||
        contact.other.kind == collision::EntityKind::kObject) {
      exempt.push_back(contact.other.name);
    }
  }
  return exempt;
}

using Clock = std::chrono::steady_clock;

// What one PlanAction call is given, and what it derived before its movements are planned.
struct ActionCall {
  const model::Scene& scene;
  const std::shared_ptr<const collision::CollisionWorld>& world;
  const robot::InverseKinematics& ik;
  const ActionModel& action;
  const model::Slot& slot;
  const std::string& slot_label;
  const ActionPlanningOptions& options;
  const Termination& termination;
  const motion::JointMetric& metric;
  const ActionGoals& goals;
  const CostToGo& cost_to_go;  // for kLookahead only
  motion::TimeParametrizationOptions timing;
};

// The action's movements, in order, planned one after the other: the state they share is the checker and
// what the gripper holds, the object and grasp the first movement chose, and the configuration reached.
class MovementSequence {
 public:
  MovementSequence(const ActionCall& call, std::unique_ptr<collision::CollisionChecker> checker,
                   std::vector<std::string> start_exempt, const std::vector<double>& start, ActionProfile profile)
      : call_(call), checker_(std::move(checker)), start_exempt_(std::move(start_exempt)), current_(start) {
    plan_.profile = profile;
    carried_.safety = call.options.safety;
  }

  // The plan of every movement, or the first movement's failure.
  absl::StatusOr<ActionPlan> Plan() && {
    for (const Movement& movement : call_.action.movements) {
      if (auto s = movement.kind == MovementKind::kGripper ? ActGripper(movement) : Move(movement); !s.ok()) return s;
    }
    return std::move(plan_);
  }

 private:
  // The gripper acts in place; closing it attaches the chosen object in its grasp, opening releases it.
  absl::Status ActGripper(const Movement& movement) {
    if (movement.gripper == GripperCommand::kClose && chosen_object_ != nullptr) {
      const ObjectGrasps* object = nullptr;
      for (const auto& candidate : call_.goals.objects) {
        if (candidate.object_id == plan_.object_id) object = &candidate;
      }
      if (object != nullptr) {
        carried_.carried = CarriedObject(*chosen_object_, object->grasps[plan_.grasp_index]);
        carried_.carried_grasp = plan_.grasp_index;
        if (auto s = checker_->Attach(*carried_.carried); !s.ok()) return s;
      }
    } else if (movement.gripper == GripperCommand::kOpen && checker_->has_attached_object()) {
      // Released, the object stays in the slot: what follows is checked against it there.
      checker_->Detach();
      carried_.carried.reset();
      carried_.carried_grasp = -1;
      auto placed = call_.world->WithObjectAt(plan_.object_id, call_.slot.pose);
      if (!placed.ok()) return placed.status();
      checker_ = std::make_unique<collision::CollisionChecker>(*placed, call_.options.safety);
      if (auto s = checker_->SetHumanCapsules(call_.options.human); !s.ok()) return s;
    }
    PlannedMovement planned;
    planned.name = movement.name;
    planned.goal = current_;
    planned.duration_s = movement.duration_s;
    plan_.duration_s += planned.duration_s;
    plan_.movements.push_back(std::move(planned));
    return absl::OkStatus();
  }

  // The order in which a movement's goals are checked (as many as it plans to) and, for the single-goal
  // strategies, tried.
  std::vector<size_t> Preference(const std::vector<Goal>& movement_goals, const std::vector<size_t>& among) const {
    return call_.options.strategy == ActionStrategy::kSingleGoal
               ? CartesianNearestFirst(call_.scene, call_.goals, call_.ik.kinematics(), call_.metric, current_,
                                       movement_goals, among)
               : ByDistance(call_.metric, current_, movement_goals, among);
  }

  // The goals the movement may end at, checked: once the first movement has chosen, only those of that
  // object and grasp.
  absl::StatusOr<std::vector<size_t>> Candidates(const Movement& movement, const std::vector<Goal>& movement_goals) {
    std::vector<size_t> candidates;
    for (size_t i = 0; i < movement_goals.size(); ++i) {
      const Goal& goal = movement_goals[i];
      if (!chosen() || (goal.object_id == plan_.object_id && goal.grasp_index == plan_.grasp_index)) {
        candidates.push_back(i);
      }
    }
    const Clock::time_point checks_started = Clock::now();
    auto checked = CheckedCandidates(call_.scene, call_.slot, call_.goals, movement, movement_goals,
                                     Preference(movement_goals, candidates), *checker_,
                                     call_.options.movement.max_goals, call_.termination);
    // The goal checks set their own conditions: back to what the gripper holds.
    if (carried_.carried) {
      if (auto s = checker_->Attach(*carried_.carried); !s.ok()) return s;
    } else {
      checker_->Detach();
    }
    if (!checked.ok()) return ByDeadline(checked.status(), call_.termination);
    // Deferred from goal generation, and counted there.
    const double checks_s = SecondsSince(checks_started);
    plan_.profile.collision_s += checks_s;
    plan_.profile.goal_generation_s += checks_s;
    if (checked->empty()) {
      return absl::FailedPreconditionError(StrCat("movement ", movement.name, ": no goal left for object \"",
                                                  plan_.object_id, "\" in grasp ", plan_.grasp_index));
    }
    return checked;
  }

  // What the movement may touch (at the pick the gripper closes around the object) and what the margin does
  // not hold against along it.
  absl::Status SetConditions(const Movement& movement, size_t movement_index) {
    carried_.allowed_objects = chosen() && movement.target == TargetKind::kPick
                                   ? std::vector<std::string>{plan_.object_id}
                                   : std::vector<std::string>{};
    if (auto s = checker_->SetAllowedObjects(carried_.allowed_objects); !s.ok()) return s;
    carried_.margin_exempt.clear();
    if (chosen_object_ != nullptr) {
      carried_.margin_exempt = MarginExemptAlong(movement, call_.scene, call_.slot, *chosen_object_);
    }
    if (movement_index == 0) {
      carried_.margin_exempt.insert(carried_.margin_exempt.end(), start_exempt_.begin(), start_exempt_.end());
    }
    return checker_->SetMarginExempt(carried_.margin_exempt);
  }

  absl::StatusOr<MovementChoice> PlanByStrategy(const MovementContext& context, const Movement& movement,
                                                size_t movement_index) const {
    switch (call_.options.strategy) {
      case ActionStrategy::kMultiGoal:
        return PlanMultiGoal(context);
      case ActionStrategy::kSingleGoal:
      case ActionStrategy::kJointNearestGoal:
        return PlanSingleGoal(context, Preference(context.goals, context.candidates));
      case ActionStrategy::kPrecomputed:
        return PlanPrecomputed(context, carried_, movement.target, call_.slot_label, plan_.grasp_index);
      case ActionStrategy::kLookahead:
        return PlanLookahead(context, call_.cost_to_go.cost[movement_index]);
    }
    return absl::InternalError("unknown action strategy");
  }

  // Whether the way down from `end`, an approach pose of movement `movement_index`, to its grasp or place is
  // a straight segment. Leaves the checker in this movement's conditions.
  absl::StatusOr<bool> WayDownClear(const Goal& end, size_t movement_index) {
    const model::Object* object = model::FindObject(call_.scene, end.object_id);
    if (object == nullptr) return true;
    const MovementGoals& next = call_.goals.movements[movement_index + 1];
    const Movement& down =
        *std::find_if(call_.action.movements.begin(), call_.action.movements.end(),
                      [&](const Movement& m) { return m.kind == MovementKind::kMove && m.target == next.target; });
    auto clear = ApproachClear(*checker_, call_.options, end, next.goals, down,
                               MarginExemptAlong(down, call_.scene, call_.slot, *object), call_.metric);
    if (auto s = checker_->SetAllowedObjects(carried_.allowed_objects); !s.ok()) return s;
    if (auto s = checker_->SetMarginExempt(carried_.margin_exempt); !s.ok()) return s;
    return clear;
  }

  // The strategy's plan for the movement. The way down from an approach pose to its grasp or place is a
  // straight segment when it is clear; a pose whose way down is blocked (the bow of a joint-space line into
  // a post or a neighbour) would leave the next movement a blind search of a narrow passage. Online
  // strategies drop such a goal from `remaining` (the context's candidates) and plan again; the
  // pre-computed baseline keeps its key points, blind as it is.
  absl::StatusOr<MovementChoice> PlanClearOfDeadEnds(const MovementContext& context, std::vector<size_t>& remaining,
                                                     const Movement& movement, size_t movement_index) {
    const auto& goal_sets = call_.goals.movements;
    const bool approach_follows = call_.options.strategy != ActionStrategy::kPrecomputed &&
                                  movement_index + 1 < goal_sets.size() &&
                                  (goal_sets[movement_index + 1].target == TargetKind::kPick ||
                                   goal_sets[movement_index + 1].target == TargetKind::kPlace);
    for (int attempt = 1;; ++attempt) {
      auto choice = PlanByStrategy(context, movement, movement_index);
      if (!choice.ok() || !approach_follows || choice->result.status != motion::MovementStatus::kExactSolution ||
          attempt == kApproachAttempts) {
        return choice;
      }
      auto clear = WayDownClear(context.goals[choice->goal], movement_index);
      if (!clear.ok()) return clear.status();
      if (*clear) return choice;
      std::erase(remaining, choice->goal);
      if (remaining.empty()) return choice;
    }
  }

  // The time-optimal trajectory of `choice`, checked at half the planner's resolution; a path that fails
  // that check is planned again to the same goal at that resolution, and `choice` becomes that plan.
  absl::StatusOr<motion::Trajectory> TrajectoryOf(const Movement& movement, const MovementContext& context,
                                                  MovementChoice& choice, const Goal& reached) {
    const double fine = call_.options.movement.resolution / 2;
    const double weight = call_.options.movement.prismatic_weight;
    Clock::time_point parametrization_started = Clock::now();
    auto trajectory = ParametrizeCollisionFree(choice.result.waypoints, call_.timing, *checker_, fine, weight);
    plan_.profile.parametrization_s += SecondsSince(parametrization_started);
    if (trajectory.ok() && !trajectory->has_value()) {
      motion::MovementPlanningOptions finer = call_.options.movement;
      finer.resolution = fine;
      const Clock::time_point replanning_started = Clock::now();
      absl::StatusOr<MovementChoice> again;
      if (choice.key_goal) {
        auto result = PlanToConfigurations(context, {reached.q}, finer, call_.options.movement_budget_s);
        if (result.ok()) again = MovementChoice{*std::move(result), 0, 1, PathSource::kPlanned, reached};
        else again = result.status();
      } else {
        again = PlanTo(context, {choice.goal}, finer, call_.options.movement_budget_s);
      }
      plan_.profile.planner_s += SecondsSince(replanning_started);
      if (!again.ok()) return again.status();
      if (again->result.status != motion::MovementStatus::kExactSolution) {
        return ByDeadline(MovementFailed(movement.name, again->result), call_.termination);
      }
      again->result.planning_time_s += choice.result.planning_time_s;
      again->source = choice.source == PathSource::kPlanned ? PathSource::kPlanned : PathSource::kCacheFallback;
      again->goal_count = choice.goal_count;
      choice = *std::move(again);
      parametrization_started = Clock::now();
      trajectory = ParametrizeCollisionFree(choice.result.waypoints, call_.timing, *checker_, fine, weight);
      plan_.profile.parametrization_s += SecondsSince(parametrization_started);
    }
    if (!trajectory.ok()) return trajectory.status();
    if (!trajectory->has_value()) {
      return absl::FailedPreconditionError(
          StrCat("movement ", movement.name, ": no trajectory clear of contact at ", fine, " rad resolution"));
    }
    return **std::move(trajectory);
  }

  // A movement of the arm: planned by the strategy to the goals left to it, then parametrized in time.
  absl::Status Move(const Movement& movement) {
    if (next_goals_ >= call_.goals.movements.size()) return absl::InternalError("goal generation skipped a movement");
    const size_t movement_index = next_goals_++;  // goals.movements follow the action's kMove movements in order
    const std::vector<Goal>& movement_goals = call_.goals.movements[movement_index].goals;
    auto candidates = Candidates(movement, movement_goals);
    if (!candidates.ok()) return candidates.status();
    if (auto s = SetConditions(movement, movement_index); !s.ok()) return s;
    std::vector<size_t> remaining = *std::move(candidates);  // less the dead-end approach poses
    const MovementContext context{*checker_,      call_.metric, call_.options,    current_,
                                  movement_goals, remaining,    call_.termination};
    const Clock::time_point planning_started = Clock::now();
    auto choice = PlanClearOfDeadEnds(context, remaining, movement, movement_index);
    if (!choice.ok()) return choice.status();
    plan_.profile.planner_s += SecondsSince(planning_started);
    if (choice->result.status != motion::MovementStatus::kExactSolution) {
      return ByDeadline(MovementFailed(movement.name, choice->result), call_.termination);
    }
    const Goal reached = choice->key_goal ? *choice->key_goal : movement_goals[choice->goal];
    if (!chosen()) {
      plan_.object_id = reached.object_id;
      plan_.grasp_index = reached.grasp_index;
      chosen_object_ = model::FindObject(call_.scene, plan_.object_id);
      chosen_ = true;
    }
    auto trajectory = TrajectoryOf(movement, context, *choice, reached);
    if (!trajectory.ok()) return trajectory.status();
    PlannedMovement planned;
    planned.name = movement.name;
    planned.goal = reached.q;
    planned.cost_rad = choice->result.cost;
    planned.duration_s = trajectory->duration_s;
    planned.trajectory = *std::move(trajectory);
    planned.goal_count = choice->goal_count;
    planned.source = choice->source;
    planned.waypoints = static_cast<int>(choice->result.waypoints.size());
    plan_.cost_rad += planned.cost_rad;
    plan_.duration_s += planned.duration_s;
    current_ = reached.q;
    plan_.movements.push_back(std::move(planned));
    // A movement whose last steps (a free straight segment, the time parametrization) ran past a
    // cancellation still ends the call: the caller asked for no plan.
    if (call_.termination.Cancelled()) {
      return ByDeadline(absl::CancelledError(StrCat("cancelled after movement ", movement.name)), call_.termination);
    }
    return absl::OkStatus();
  }

  bool chosen() const { return chosen_; }

  const ActionCall& call_;
  std::unique_ptr<collision::CollisionChecker> checker_;  // replaced once the object is placed
  const std::vector<std::string> start_exempt_;
  ActionPlan plan_;
  bool chosen_ = false;                           // the first movement chose the object and grasp
  const model::Object* chosen_object_ = nullptr;  // the scene's, once chosen
  PathQuery carried_;                             // what the gripper holds, for the path cache
  std::vector<double> current_;
  size_t next_goals_ = 0;
};

}  // namespace

std::string_view ToString(ActionStrategy strategy) {
  static constexpr std::array<std::string_view, 5> kNames = {"multi_goal", "single_goal", "precomputed", "lookahead",
                                                             "joint_nearest_goal"};
  return EnumName(strategy, kNames);
}

std::string_view ToString(PathSource source) {
  static constexpr std::array<std::string_view, 4> kNames = {"planned", "cache_hit", "cache_miss", "cache_fallback"};
  return EnumName(source, kNames);
}

absl::StatusOr<ActionPlan> PlanAction(const model::Scene& scene,
                                      const std::shared_ptr<const collision::CollisionWorld>& world,
                                      const robot::InverseKinematics& ik, const ActionModel& action,
                                      const ObjectSelector& selector, const std::string& slot_label,
                                      const std::vector<double>& start, const ActionPlanningOptions& options,
                                      const Termination& termination) {
  const Clock::time_point started = Clock::now();
  if (auto s = ValidateActionOptions(options); !s.ok()) return s;
  const auto& joints = ik.kinematics().joints();
  const motion::JointMetric metric(joints, options.movement.prismatic_weight);
  const model::Slot* slot = model::FindSlot(scene, slot_label);
  if (slot == nullptr) return absl::NotFoundError(StrCat("slot ", slot_label, " unknown"));
  auto checker = std::make_unique<collision::CollisionChecker>(world, options.safety);
  if (auto s = checker->SetHumanCapsules(options.human); !s.ok()) return s;
  std::vector<std::string> start_exempt = StartExempt(*checker, start);
  GoalGenerationOptions goal_options = options.goals;
  if (goal_options.seed.empty()) goal_options.seed = start;
  // Of thousands of goals a movement plans to the max_goals nearest: only those are checked
  // (CheckedCandidates). The pre-computed baseline picks its key points among all objects and grasps and
  // falls back to the nearest goals, so it gets every goal checked.
  goal_options.checks = options.strategy == ActionStrategy::kPrecomputed ? GoalChecks::kEvery : GoalChecks::kWitness;
  ActionProfile profile;
  const Clock::time_point goals_started = Clock::now();
  auto goals = GenerateGoals(scene, action, selector, slot_label, ik, *checker, goal_options, termination);
  profile.goal_generation_s = SecondsSince(goals_started);
  if (!goals.ok()) return ByDeadline(goals.status(), termination);
  profile.ik_s = goals->ik_s;
  profile.collision_s = goals->collision_s;
  const CostToGo cost_to_go =
      options.strategy == ActionStrategy::kLookahead ? ComputeCostToGo(*goals, metric) : CostToGo{};
  ActionCall call{scene, world, ik, action, *slot, slot_label, options, termination, metric, *goals, cost_to_go, {}};
  for (const auto& joint : joints) call.timing.max_velocity.push_back(joint.limits.velocity);
  call.timing.max_acceleration = AccelerationLimits(joints, options.max_acceleration);
  auto plan = MovementSequence(call, std::move(checker), std::move(start_exempt), start, profile).Plan();
  if (plan.ok()) plan->planning_time_s = SecondsSince(started);
  return plan;
}

}  // namespace tandem::action
