#pragma once
// Plans one movement of the robot (track + UR5) from a start configuration to the nearest-in-cost member of
// a GOAL SET, all goals at once, with OMPL's InformedRRT* and a GoalStates goal (DESIGN.md, "Action level").
// The informed sampler draws from the union of one ellipsoid per goal, so a far goal only costs samples
// while it can still beat the best path; goals that cannot are pruned before solving.
//
// Joint space: one RealVectorStateSpace whose bounds are the joint limits, with the track's coordinate
// multiplied by `prismatic_weight` (the same convention and default as collision::MotionValidatorOptions,
// 1 rad per metre), so that OMPL's Euclidean distance, the path length objective and the informed
// ellipsoids all weigh a metre of track like a radian of arm. Costs are weighted joint-space lengths (rad).
// Continuous joints, which have no limits, are bounded to [-2 pi, 2 pi]. The sampled box is narrowed to the
// span of the start and goals plus options.search_margin (see there for why).
//
// Reproducibility: OMPL 1.5.2 seeds every RNG it creates from one process-wide seed sequence
// (ompl::RNG::setSeed; RNG::setLocalSeed exists but the informed sampler's RNG is private). The planner
// therefore restarts that sequence at `seed` and creates every OMPL object that owns an RNG (samplers,
// nearest-neighbour structure, planner, path simplifier) under one process-wide mutex, before solving. The
// same inputs and seed give the same path in any process, as long as no other code creates OMPL RNGs
// concurrently; solves themselves run in parallel.
//
// Thread safety: PlanToGoalSet uses `checker` for the whole call; give each thread its own checker.

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/termination.h"
#include "core/collision/collision_checker.h"

namespace tandem::motion {

// How a movement planning call ended, in the spirit of ompl::base::PlannerStatus.
enum class MovementStatus {
  kExactSolution,  // a collision-free path to one goal (possibly stopped by the budget while improving it)
  kNoSolution,     // the planner stopped without a valid path for another reason (e.g. a path failed its re-check)
  kTimeout,        // the deadline or the iteration cap came before any path was found
  kCancelled,      // the termination's cancellation returned true; no path is returned
  kInvalidStart,   // the start is in collision or outside the joint limits
  kNoValidGoal,    // every goal is in collision, outside the joint limits or pruned by cost_bound
};

// The enumerator's name without the leading k ("ExactSolution"), for logs and status messages.
std::string_view ToString(MovementStatus status);

// How the planner searches each band of goals.
enum class SearchKind {
  // Informed RRT*: improves its path until it converges or the budget ends (the paper's planner).
  kOptimizing,
  // RRT-Connect, then the shortcuts of `simplify`: two trees, one from the start and one from the goals,
  // stop at their first connection. A path through a narrow detour in a fraction of RRT*'s time (RRT*
  // grows one tree and only aims at the goal now and then), but no shorter than that first one.
  kFeasible,
};

struct MovementPlanningOptions {
  SearchKind search = SearchKind::kOptimizing;
  // Cost convergence: the solve stops once the best cost improved by less than this fraction over the last
  // `convergence_iterations` iterations, or is within this fraction of the straight-line lower bound of
  // the nearest kept goal (no path can then improve it by more). In [0, 1).
  double convergence_fraction = 0.01;
  // > 0. Late RRT* iterations are the expensive ones (k-nearest rewiring): a short window ends a
  // converged search soon.
  int convergence_iterations = 200;
  // Kept goals, the nearest by straight-line lower bound; > 0. InformedRRT*'s rejection sampling slows
  // down past about 100 goals (DESIGN.md, Install notes).
  int max_goals = 100;
  // A cost (rad) the movement must beat, e.g. a path already known; goals whose lower bound is not below
  // it are pruned. nullopt: no known cost.
  std::optional<double> cost_bound;
  // Seed of every OMPL random number generator of the call; > 0 (OMPL ignores 0).
  std::uint64_t seed = 1;
  // RRT*'s extension range in weighted rad; 0 lets OMPL pick 20 % of the space's extent, which for the
  // cell's +-2 pi joints makes every edge hundreds of collision checks, paid again at every rewiring.
  double range = 1.0;
  // The sampled box: per joint, the span of the start and the kept goals widened by this margin (weighted
  // rad) on each side, within the joint limits; infinity samples the whole limits. Why: the cell's +-2 pi
  // joints make the full box so large that, before its first solution (when informed sampling starts),
  // RRT* spends its samples far away and misses a short detour around a post. Paths that must leave the
  // box are not found.
  double search_margin = 0.5;
  // Collision checking resolution of planner and path re-check, rad (collision::MotionValidatorOptions).
  double resolution = 0.01;
  // Radians a metre of track counts as, in the state space, the cost and the collision resolution.
  double prismatic_weight = 1.0;
  // Shortcut the path (ompl::geometric::PathSimplifier::reduceVertices and shortcutPath) before returning.
  bool simplify = true;
};

// The outcome of PlanToGoalSet.
struct MovementResult {
  MovementStatus status = MovementStatus::kNoSolution;
  // Joint vectors in real units (rad, m), start first and the reached goal, exactly as given, last. Every
  // straight segment between consecutive waypoints passed collision::MotionValidator at
  // options.resolution. Empty unless status is kExactSolution.
  std::vector<std::vector<double>> waypoints;
  int goal_index = -1;  // index in `goals` of the goal reached; -1 without a path
  double cost = 0.0;    // weighted joint-space length of `waypoints`, rad; 0 without a path
  double planning_time_s = 0.0;  // the whole call, including goal filtering and shortcutting
  int iterations = 0;            // RRT* iterations; for kFeasible, RRT-Connect's polls of the termination
  int goals_considered = 0;      // goals left after the validity, cost_bound and max_goals filters
  // The deadline or the iteration cap ended a search before it had a path, or came before every goal
  // that could beat the path had been searched: a path returned then (say the straight one to a far goal)
  // may be far from what the goal set allows.
  bool cut_short = false;
};

// Plans from `start` to any of `goals` (each a joint vector in the order of RobotModel::joints()) in the
// world and with the allowed objects, human and carried object of `checker`. A single-goal plan is a goal
// set of size one. The planner is anytime: it returns its best path when `termination`'s deadline or its
// cap on RRT* iterations (over the whole call) comes, and kCancelled as soon as its cancellation (polled
// every iteration) returns true. With a cap and no deadline a seeded call repeats exactly. Errors: INVALID_ARGUMENT naming the value for a start or goal of the wrong size or with
// a non-finite position, an empty goal set, or an option out of its range. Planning failures are statuses
// of the result, not errors.
absl::StatusOr<MovementResult> PlanToGoalSet(collision::CollisionChecker& checker, std::span<const double> start,
                                             const std::vector<std::vector<double>>& goals,
                                             const MovementPlanningOptions& options, const Termination& termination);

}  // namespace tandem::motion
