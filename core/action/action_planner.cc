#include "core/action/action_planner.h"

#include "core/common/enum_names.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "core/action/cost_to_go.h"
#include "core/collision/collision_checker.h"
#include "core/collision/motion_validator.h"
#include "core/common/str_cat.h"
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

// Plans to `targets` within `budget_s` (and the call's termination) and `iteration_share` of its cap.
absl::StatusOr<MovementChoice> PlanTo(const MovementContext& c, const std::vector<size_t>& targets,
                                      const motion::MovementPlanningOptions& options, double budget_s,
                                      int iteration_share = 1) {
  std::vector<std::vector<double>> configurations;
  for (size_t i : targets) configurations.push_back(c.goals[i].q);
  Termination movement = c.termination.Within(budget_s);
  if (movement.max_iterations != std::numeric_limits<std::int64_t>::max()) {
    movement.max_iterations = std::max<std::int64_t>(1, movement.max_iterations / iteration_share);
  }
  auto result = motion::PlanToGoalSet(c.checker, c.current, configurations, options, movement);
  if (!result.ok()) return result.status();
  MovementChoice choice;
  choice.goal_count = static_cast<int>(targets.size());
  if (result->status == motion::MovementStatus::kExactSolution) choice.goal = targets[result->goal_index];
  choice.result = *std::move(result);
  return choice;
}

// The candidates, closest to the current configuration in joint space first: the single-goal baseline's
// order of choice.
std::vector<size_t> NearestFirst(const MovementContext& c) {
  std::vector<std::pair<double, size_t>> by_distance;
  for (size_t i : c.candidates) by_distance.push_back({c.metric.Distance(c.current, c.goals[i].q), i});
  std::stable_sort(by_distance.begin(), by_distance.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<size_t> order;
  for (const auto& entry : by_distance) order.push_back(entry.second);
  return order;
}

// kSingleGoal: the nearest candidate; when the planner fails on it (no path within the budget), the next
// nearest, up to single_goal_attempts goals, each with the full budget, as a user of a single-goal planner
// would retry rather than give up the task.
// `order`: the candidates as NearestFirst gives them.
absl::StatusOr<MovementChoice> PlanSingleGoal(const MovementContext& c, const std::vector<size_t>& order) {
  double total_time = 0.0;
  absl::StatusOr<MovementChoice> choice;
  for (int attempt = 0; attempt < c.options.single_goal_attempts && attempt < static_cast<int>(order.size()); ++attempt) {
    choice = PlanTo(c, {order[attempt]}, c.options.movement, c.options.movement_budget_s);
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

// kPrecomputed: the nearest goal's path from the cache, re-checked in the current world.
absl::StatusOr<MovementChoice> PlanPrecomputed(const MovementContext& c, const PathQuery& query_base) {
  const std::vector<size_t> order = NearestFirst(c);
  const size_t goal = order.front();
  PathQuery query = query_base;
  query.from = c.current;
  query.to = c.goals[goal].q;
  auto cached = c.options.path_cache->Path(query, c.options.movement, c.termination.Within(c.options.movement_budget_s));
  if (!cached.ok()) return cached.status();
  if (cached->result.status == motion::MovementStatus::kCancelled) return MovementChoice{cached->result, goal, 1};
  if (cached->result.status == motion::MovementStatus::kExactSolution) {
    collision::MotionValidator validator(c.checker, {.resolution = c.options.movement.resolution,
                                                     .prismatic_weight = c.options.movement.prismatic_weight});
    const auto& waypoints = cached->result.waypoints;
    bool valid = true;
    for (size_t i = 1; i < waypoints.size() && valid; ++i) valid = validator.Check(waypoints[i - 1], waypoints[i]).valid;
    if (valid) {
      MovementChoice choice{cached->result, goal, 1, cached->hit ? PathSource::kCacheHit : PathSource::kCacheMiss};
      choice.result.goal_index = 0;
      return choice;
    }
  }
  // Blind to what moved since, or unplannable on the cache's world: plan this one online, as single-goal.
  auto online = PlanSingleGoal(c, order);
  if (online.ok()) online->source = PathSource::kCacheFallback;
  return online;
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

// The time-optimal trajectory along `waypoints`, its samples checked at `check_resolution` in the current
// world. The corner blends leave the validated polyline by up to max_deviation; where that touches
// something the robot stops at the corners instead and follows the polyline. nullopt when that too
// touches: the planner's coarser resolution missed a grazing contact.
absl::StatusOr<std::optional<motion::Trajectory>> ParametrizeCollisionFree(
    const std::vector<std::vector<double>>& waypoints, motion::TimeParametrizationOptions timing,
    collision::CollisionChecker& checker, double check_resolution, double prismatic_weight) {
  for (const double deviation : {timing.max_deviation, 0.0}) {
    timing.max_deviation = deviation;
    auto trajectory = motion::ParametrizeTimeOptimal(waypoints, timing);
    if (!trajectory.ok()) return trajectory.status();
    if (SamplesCollisionFree(*trajectory, checker, check_resolution, prismatic_weight)) return *std::move(trajectory);
  }
  return std::nullopt;
}

// `world` with `object_id` moved to the slot `slot_label`, as it is once released there.
absl::StatusOr<std::shared_ptr<const collision::CollisionWorld>> PlacedWorld(const model::Scene& scene,
                                                                            const collision::CollisionWorld& world,
                                                                            const std::string& object_id,
                                                                            const std::string& slot_label) {
  model::Scene placed = scene;
  if (!model::PlaceObjectInSlot(placed, object_id, slot_label)) {
    return absl::NotFoundError(StrCat("object ", object_id, " or slot ", slot_label, " unknown"));
  }
  return collision::CollisionWorld::Create(world.robot(), placed, world.acm());
}

}  // namespace

std::string_view ToString(ActionStrategy strategy) {
  static constexpr std::array<std::string_view, 4> kNames = {"multi_goal", "single_goal", "precomputed", "lookahead"};
  return EnumName(strategy, kNames);
}

std::string_view ToString(PathSource source) {
  static constexpr std::array<std::string_view, 4> kNames = {"planned", "cache_hit", "cache_miss", "cache_fallback"};
  return EnumName(source, kNames);
}

absl::StatusOr<ActionPlan> PlanAction(const model::Scene& scene, std::shared_ptr<const collision::CollisionWorld> world,
                                      const robot::InverseKinematics& ik, const ActionModel& action,
                                      const ObjectSelector& selector, const std::string& slot_label,
                                      const std::vector<double>& start, const ActionPlanningOptions& options,
                                      const Termination& termination) {
  const auto started = std::chrono::steady_clock::now();
  if (!(options.movement_budget_s > 0.0) || !std::isfinite(options.movement_budget_s)) {
    return absl::InvalidArgumentError(StrCat("movement_budget_s: ", options.movement_budget_s, " must be > 0 s"));
  }
  if (options.strategy == ActionStrategy::kPrecomputed && options.path_cache == nullptr) {
    return absl::InvalidArgumentError("strategy precomputed needs a path cache");
  }
  if (options.single_goal_attempts < 1) {
    return absl::InvalidArgumentError(StrCat("single_goal_attempts: ", options.single_goal_attempts, " must be >= 1"));
  }
  if (options.lookahead_goals < 1) {
    return absl::InvalidArgumentError(StrCat("lookahead_goals: ", options.lookahead_goals, " must be >= 1"));
  }
  const auto& joints = ik.kinematics().joints();
  const motion::JointMetric metric(joints, options.movement.prismatic_weight);
  auto checker = std::make_unique<collision::CollisionChecker>(world);
  if (auto s = checker->SetHumanCapsules(options.human); !s.ok()) return s;
  GoalGenerationOptions goal_options = options.goals;
  if (goal_options.seed.empty()) goal_options.seed = start;
  using Clock = std::chrono::steady_clock;
  const auto seconds_since = [](Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); };
  ActionProfile profile;
  const Clock::time_point goals_started = Clock::now();
  auto goals = GenerateGoals(scene, action, selector, slot_label, ik, *checker, goal_options, termination);
  profile.goal_generation_s = seconds_since(goals_started);
  if (!goals.ok()) return ByDeadline(goals.status(), termination);
  profile.ik_s = goals->ik_s;
  profile.collision_s = goals->collision_s;
  const CostToGo cost_to_go = options.strategy == ActionStrategy::kLookahead ? ComputeCostToGo(*goals, metric) : CostToGo{};

  motion::TimeParametrizationOptions timing;
  for (const auto& joint : joints) timing.max_velocity.push_back(joint.limits.velocity);
  timing.max_acceleration = AccelerationLimits(joints, options.max_acceleration);

  ActionPlan plan;
  bool chosen = false;
  PathQuery carried;  // what the gripper holds, for the path cache
  std::vector<double> current = start;
  size_t next_goals = 0;  // goals->movements follow the action's kMove movements in order
  for (const Movement& movement : action.movements) {
    PlannedMovement planned;
    planned.name = movement.name;
    if (movement.kind == MovementKind::kGripper) {
      // The gripper acts in place; closing it attaches the chosen object in its grasp, opening releases it.
      if (movement.gripper == GripperCommand::kClose && chosen) {
        const ObjectGrasps* object = nullptr;
        for (const auto& candidate : goals->objects) {
          if (candidate.object_id == plan.object_id) object = &candidate;
        }
        const auto scene_object = std::find_if(scene.objects.begin(), scene.objects.end(),
                                               [&](const model::Object& o) { return o.id == plan.object_id; });
        if (object && scene_object != scene.objects.end()) {
          carried.carried = CarriedObject(*scene_object, object->grasps[plan.grasp_index]);
          carried.carried_grasp = plan.grasp_index;
          if (auto s = checker->Attach(*carried.carried); !s.ok()) return s;
        }
      } else if (movement.gripper == GripperCommand::kOpen && checker->has_attached_object()) {
        // Released, the object stays in the slot: what follows is checked against it there.
        checker->Detach();
        carried.carried.reset();
        carried.carried_grasp = -1;
        auto placed = PlacedWorld(scene, *world, plan.object_id, slot_label);
        if (!placed.ok()) return placed.status();
        checker = std::make_unique<collision::CollisionChecker>(*placed);
        if (auto s = checker->SetHumanCapsules(options.human); !s.ok()) return s;
      }
      planned.goal = current;
      planned.duration_s = movement.duration_s;
      plan.duration_s += planned.duration_s;
      plan.movements.push_back(std::move(planned));
      continue;
    }
    if (next_goals >= goals->movements.size()) return absl::InternalError("goal generation skipped a movement");
    const size_t movement_index = next_goals++;
    const std::vector<Goal>& movement_goals = goals->movements[movement_index].goals;
    // Once the first movement has chosen, only goals of that object and grasp remain.
    std::vector<size_t> candidates;
    for (size_t i = 0; i < movement_goals.size(); ++i) {
      const Goal& goal = movement_goals[i];
      if (!chosen || (goal.object_id == plan.object_id && goal.grasp_index == plan.grasp_index)) candidates.push_back(i);
    }
    if (candidates.empty()) {
      return absl::FailedPreconditionError(StrCat("movement ", movement.name, ": no goal left for object \"",
                                                  plan.object_id, "\" in grasp ", plan.grasp_index));
    }
    // At the pick the gripper closes around the object: it may touch it.
    carried.allowed_objects = chosen && movement.target == TargetKind::kPick ? std::vector<std::string>{plan.object_id}
                                                                            : std::vector<std::string>{};
    if (auto s = checker->SetAllowedObjects(carried.allowed_objects); !s.ok()) return s;
    const MovementContext context{*checker, metric, options, current, movement_goals, candidates, termination};
    const Clock::time_point planning_started = Clock::now();
    absl::StatusOr<MovementChoice> choice;
    switch (options.strategy) {
      case ActionStrategy::kMultiGoal:
        choice = PlanTo(context, candidates, options.movement, options.movement_budget_s);
        break;
      case ActionStrategy::kSingleGoal:
        choice = PlanSingleGoal(context, NearestFirst(context));
        break;
      case ActionStrategy::kPrecomputed:
        choice = PlanPrecomputed(context, carried);
        break;
      case ActionStrategy::kLookahead:
        choice = PlanLookahead(context, cost_to_go.cost[movement_index]);
        break;
    }
    profile.planner_s += seconds_since(planning_started);
    if (!choice.ok()) return choice.status();
    if (choice->result.status != motion::MovementStatus::kExactSolution) {
      return ByDeadline(MovementFailed(movement.name, choice->result), termination);
    }
    const Goal& reached = movement_goals[choice->goal];
    if (!chosen) {
      plan.object_id = reached.object_id;
      plan.grasp_index = reached.grasp_index;
      chosen = true;
    }
    // Every trajectory is checked at half the planner's resolution; a path that fails it is planned again
    // to the same goal at that resolution.
    const double fine = options.movement.resolution / 2;
    Clock::time_point parametrization_started = Clock::now();
    auto trajectory = ParametrizeCollisionFree(choice->result.waypoints, timing, *checker, fine, options.movement.prismatic_weight);
    profile.parametrization_s += seconds_since(parametrization_started);
    if (trajectory.ok() && !trajectory->has_value()) {
      motion::MovementPlanningOptions finer = options.movement;
      finer.resolution = fine;
      const Clock::time_point replanning_started = Clock::now();
      auto again = PlanTo(context, {choice->goal}, finer, options.movement_budget_s);
      profile.planner_s += seconds_since(replanning_started);
      if (!again.ok()) return again.status();
      if (again->result.status != motion::MovementStatus::kExactSolution) {
        return ByDeadline(MovementFailed(movement.name, again->result), termination);
      }
      again->result.planning_time_s += choice->result.planning_time_s;
      again->source = choice->source == PathSource::kPlanned ? PathSource::kPlanned : PathSource::kCacheFallback;
      again->goal_count = choice->goal_count;
      choice = std::move(again);
      parametrization_started = Clock::now();
      trajectory = ParametrizeCollisionFree(choice->result.waypoints, timing, *checker, fine, options.movement.prismatic_weight);
      profile.parametrization_s += seconds_since(parametrization_started);
    }
    if (!trajectory.ok()) return trajectory.status();
    if (!trajectory->has_value()) {
      return absl::FailedPreconditionError(StrCat("movement ", movement.name, ": no trajectory clear of contact at ", fine,
                                                  " rad resolution"));
    }
    planned.goal = reached.q;
    planned.cost_rad = choice->result.cost;
    planned.duration_s = (*trajectory)->duration_s;
    planned.trajectory = **std::move(trajectory);
    planned.goal_count = choice->goal_count;
    planned.source = choice->source;
    planned.waypoints = static_cast<int>(choice->result.waypoints.size());
    plan.cost_rad += planned.cost_rad;
    plan.duration_s += planned.duration_s;
    current = reached.q;
    plan.movements.push_back(std::move(planned));
    // A movement whose last steps (a free straight segment, the time parametrization) ran past a
    // cancellation still ends the call: the caller asked for no plan.
    if (termination.Cancelled()) {
      return ByDeadline(absl::CancelledError(StrCat("cancelled after movement ", movement.name)), termination);
    }
  }
  plan.planning_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  plan.profile = profile;
  return plan;
}

}  // namespace tandem::action
