#pragma once
// The timeline planner: plan-space refinement search over partial plans. Flaws are open tokens (planning
// flaws: apply one alternative of the token's rule) and unplaced tokens of exclusive timelines
// (scheduling flaws: choose the token's place in its timeline's sequence, which orders it against every
// token it could overlap), and placed tokens of two values that may not overlap, not yet ordered
// (separation flaws: choose which goes first; these come before any other). The flaw to resolve next comes from the
// hierarchy of the rules: variables in rule triggers before variables in rule bodies, planning before scheduling on the
// same level; among planning flaws, forced rules (one alternative) first, then the strongest preference between
// timelines (fail first). Where tokens of different timelines are ordered, the domain is planned as list scheduling
// does instead: the rules in the order their tokens can start, each new token placed at once.
//
// Only controllable plans are kept: a child whose temporal network squeezes a contingent link (a duration
// the environment chooses) is pruned, and a plan is recorded only when it is dynamically controllable, so
// every duration bound a plan shows is one a dispatcher can keep. Where the domain has deadlines, partial
// plans are checked for dynamic controllability too, when they are taken up for expansion.
//
// The search is branch and bound, anytime: a greedy dive gives a first plan, then the strategy's search
// continues under the budget (OPTIMIZED plunges into the best child of every node it takes up), pruning
// every partial plan whose makespan bound is not below the best plan's, until the best is proven within
// the stop gap. It returns the best plan (and the Pareto front of the plans found) with a lower bound on
// the makespan. Children are evaluated in place (checkpoint, refine, rollback of the plan) and an open
// node keeps a stored ancestor and the few resolvers from it, not a copy of its parent.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/termination.h"
#include "core/timeline/domain.h"
#include "core/timeline/partial_plan.h"

namespace tandem::timeline {

// The search strategies, by the names the API gives them (v1::ProcessStrategy); the process planner adds
// the fixed-duration baseline as a way of compiling the model, not as a search.
enum class Strategy {
  // Best-first over Pareto dominance of (makespan, synergy): among the open plans whose makespan estimate
  // is within `focal_factor` of the least one (a focal list, as in A*-epsilon), the least synergy first.
  kOptimized,
  // Depth-first, resolvers in their natural order.
  kDepthFirst,
  // Depth-first, children keeping the timelines' loads most balanced first (the paper's HR balancing).
  kHrBalancing,
  // Best-first on load_so_far + weight * (makespan - load_so_far).
  kWeightedAStar,
  // Random resolvers, the first complete plan (the "feasible" baseline).
  kFeasible,
};

// A plan to start from (a warm start, e.g. the plan being replanned): before its own search, the planner
// refines the root along the hint alone (each value on its hinted timeline, at the place its hinted rank
// gives it) and records the plan this reaches when the hint is still valid for the domain. The search then
// has that plan as its incumbent: it can only improve on it, and stops at once if it is within the gap. A
// search that stops at its first plan (first_solution_only) returns that plan when the hint reaches one:
// the hint is repaired (re-timed), never improved on.
struct PlanHint {
  std::map<std::string, std::string> timeline_of_value;  // value name -> state variable name
  std::map<std::string, int> rank_of_value;               // value name -> place on its timeline
  std::map<std::string, double> start_of_value;           // value name -> its start (orders exclusions)
};

struct PlannerOptions {
  Strategy strategy = Strategy::kOptimized;
  std::uint64_t seed = 1;
  double focal_factor = 1.02;
  double astar_weight = 2.0;
  // Stop at the first complete plan (baselines that do not optimize).
  bool first_solution_only = false;
  // Stop once the best plan's makespan is proven within this fraction of the lower bound (0: once it is
  // proven optimal; the budget ends the search in any case).
  double stop_gap = 0.0;
  std::optional<PlanHint> hint;
};

enum class PlannerStatus {
  kExactSolution,       // proven: no plan has a smaller expected makespan than the best (lower_bound == it)
  kApproximateSolution, // stopped by the budget with a plan
  kTimeout,             // stopped by the budget before any plan
  kCancelled,
  kInfeasible,          // the search space holds no plan
};

struct PlanResult {
  PlannerStatus status = PlannerStatus::kInfeasible;
  std::optional<PartialPlan> best;   // the plan of least makespan (least synergy among equals)
  Estimate best_estimate;
  std::vector<Estimate> pareto_front;  // non-dominated (makespan, synergy) of all plans found
  double lower_bound = 0.0;            // no plan has a smaller expected makespan
  // Why a partial plan was pruned as uncontrollable (the first one; empty if none was): with no plan,
  // it names a duration that constraints would squeeze or a conflict no dispatching strategy escapes.
  std::string controllability_conflict;
  std::int64_t nodes_expanded = 0;
  std::int64_t nodes_generated = 0;
  double planning_time_s = 0.0;
};

// Plans `domain` until the search is complete or `termination` stops it (its cap counts nodes expanded;
// cancellation is polled every 64 of them); FAILED_PRECONDITION when the goals themselves are inconsistent.
absl::StatusOr<PlanResult> Solve(const Domain& domain, const PlannerOptions& options, const Termination& termination);

}  // namespace tandem::timeline
