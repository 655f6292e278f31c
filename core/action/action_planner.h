#pragma once
// The action planner (Algorithm 1 of the paper): a symbolic robot task becomes every geometric realization
// (objects x grasps x IK solutions, from goal_generation), and the robot plans its movements one after the
// other, each from where the previous one ended to that movement's whole goal set at once. The goal
// reached by the first movement fixes the object and its grasp for the rest; from the close of the
// gripper the object rides attached to the tool. Every path is time-parametrized under the joint limits.

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/action/action_model.h"
#include "core/action/goal_generation.h"
#include "core/action/path_cache.h"
#include "core/collision/collision_world.h"
#include "core/motion/multi_goal_planner.h"
#include "core/motion/time_parametrization.h"
#include "core/robot/inverse_kinematics.h"

namespace tandem::action {

enum class ActionStrategy {
  kMultiGoal,  // plan to the whole goal set of each movement (the paper's method)
  // The paper's baseline, "the closest goal to the current robot position": the object nearest to the tool
  // in Cartesian space, in the grasp whose orientation is nearest the tool's, at the IK solution nearest to
  // the current configuration (where a solver seeded there converges); same planner and budget. When no
  // path to it is found, the next goal in that order (attempts_per_movement).
  kSingleGoal,
  // The paper's offline baseline: the nearest key point of the cell as set up, its path replayed from the
  // PathCache its offline phase filled (offline_paths.h); a replayed path that collides in the current
  // world, or one never stored, is planned online.
  kPrecomputed,
  // Beyond the paper: per movement, the goal with the least planned cost plus the lower bound of the cost
  // still ahead (cost_to_go.h), among the multi-goal choice and the lookahead_goals best by that bound.
  kLookahead,
  // The one goal closest in joint space over every object, grasp and IK solution, the next closest when no
  // path to it is found. Not the paper's baseline: choosing it weighs every goal, as multi-goal does. The
  // movement-level baseline replays its paths for the objects it was given.
  kJointNearestGoal,
};

std::string_view ToString(ActionStrategy strategy);

// The clearance the robot keeps by default, m: 1 cm from everything it need not touch...
inline constexpr double kDefaultSafetyMargin = 0.01;
// ... guaranteed between checked states that lie at most 2 x 5 mm of motion apart (collision::SafetyMargin).
// States are then checked 1.5 cm clear; a smaller allowance checks more states per segment.
inline constexpr double kDefaultSweepAllowance = 0.005;

struct ActionPlanningOptions {
  ActionStrategy strategy = ActionStrategy::kMultiGoal;
  motion::MovementPlanningOptions movement;  // per movement: seed, resolution, convergence, ...
  // Wall-clock budget of each movement's planner, s, within the call's termination; > 0.
  double movement_budget_s = 1.0;
  // Goal generation; its `checks` is PlanAction's own choice (GoalChecks::kWitness, kEvery for kPrecomputed).
  GoalGenerationOptions goals;
  // Acceleration limits of the time parametrization per joint (the URDF gives velocities only); empty:
  // 3 rad/s^2 for revolute joints and 1 m/s^2 for prismatic ones.
  std::vector<double> max_acceleration;
  // The human as the robot must keep clear of it (human_posture.h), in goals and paths; empty: nobody.
  std::vector<collision::HumanCapsule> human;
  // The clearance every goal and every trajectory keeps from the obstacles, the objects and the human,
  // along the whole trajectory (collision::SafetyMargin), except from the table and the neighbouring cubes
  // where the robot reaches down to a grasp or a place (ContactEntities), which it only does not touch.
  collision::SafetyMargin safety{.margin_m = kDefaultSafetyMargin, .sweep_allowance_m = kDefaultSweepAllowance};
  // kLookahead: candidate goals planned per movement besides the multi-goal choice, each with
  // movement_budget_s / lookahead_goals (and the termination's iteration cap likewise shared); > 0.
  int lookahead_goals = 8;
  // Searches per movement, each with the full budget, while none finds a path: kSingleGoal and
  // kJointNearestGoal (and kPrecomputed's online fallback, as kJointNearestGoal) try their goals in order; kMultiGoal
  // the goal set without its nearest goal of the search before, whose box that search sampled first
  // (motion::PlanToGoalSet). The last of two or more is a feasibility search (motion::SearchKind::kFeasible); > 0.
  int attempts_per_movement = 3;
  // kPrecomputed: the cache to replay from, filled by its offline phase; required for it, unused by the
  // others.
  PathCache* path_cache = nullptr;
};

// Where a movement's path came from.
enum class PathSource {
  kPlanned,        // planned online, on the current world
  kCacheHit,       // kPrecomputed: replayed from the cache, valid in the current world
  kCacheMiss,      // kPrecomputed: no stored path from here to the key point; planned online
  kCacheFallback,  // kPrecomputed: the stored path collides in the current world; planned online instead
};

std::string_view ToString(PathSource source);

struct PlannedMovement {
  std::string name;
  std::vector<double> goal;         // the configuration it ends at
  motion::Trajectory trajectory;    // empty samples for a gripper command (it holds the configuration)
  double cost_rad = 0.0;            // weighted joint-space length
  double duration_s = 0.0;
  int goal_count = 0;               // goals it was planned to (after filtering)
  PathSource source = PathSource::kPlanned;
  int waypoints = 0;  // of the path before time parametrization; 2: one straight joint-space segment
};

// Where an action's planning time went (s): goal generation (of which inverse kinematics and the
// collision checks of its solutions, including those of the candidates each movement checks before it
// plans), movement planning, and time parametrization with its checks.
struct ActionProfile {
  double goal_generation_s = 0.0;
  double ik_s = 0.0;
  double collision_s = 0.0;
  double planner_s = 0.0;
  double parametrization_s = 0.0;
};

struct ActionPlan {
  std::string object_id;
  int grasp_index = 0;
  std::vector<PlannedMovement> movements;
  double cost_rad = 0.0;
  double duration_s = 0.0;
  double planning_time_s = 0.0;
  ActionProfile profile;
};

// Plans `action` for the selected objects into `slot_label` from `start` against `world` (the current
// scene's). `termination` bounds the whole call (its deadline and cancellation) and each movement (its cap
// on planner iterations; each movement also within movement_budget_s). Errors name the movement that failed:
// FAILED_PRECONDITION (no goal, no path within the budget while the search was complete), DEADLINE_EXCEEDED
// (a movement's budget or the call's deadline ran out; a cancellation at the deadline counts as the
// deadline's, Termination::CancelledByDeadline), CANCELLED; INVALID_ARGUMENT for kPrecomputed without a
// path_cache, lookahead_goals < 1 or a budget out of range; goal generation's errors as they come. Nothing in
// the scene changes.
absl::StatusOr<ActionPlan> PlanAction(const model::Scene& scene,
                                      const std::shared_ptr<const collision::CollisionWorld>& world,
                                      const robot::InverseKinematics& ik, const ActionModel& action,
                                      const ObjectSelector& selector, const std::string& slot_label,
                                      const std::vector<double>& start, const ActionPlanningOptions& options,
                                      const Termination& termination);

}  // namespace tandem::action
