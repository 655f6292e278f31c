#pragma once
// PlanProcess in the core: validates a process model, compiles it for the timeline planner, searches
// with the chosen strategy under a budget, and returns the decoded plan with its objectives, the Pareto
// front found, a lower bound and statistics. Baselines: FEASIBLE is a strategy, FIXED_DURATION a way of
// compiling the model (ProcessPlanningOptions::fixed_durations).

#include <cstdint>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/process_model.h"
#include "core/timeline/planner.h"

namespace tandem::process {

struct ProcessPlanningOptions {
  // The search (timeline::Strategy: OPTIMIZED, DEPTH_FIRST, HR_BALANCING, WEIGHTED_A_STAR, FEASIBLE).
  timeline::Strategy strategy = timeline::Strategy::kOptimized;
  // The FIXED_DURATION baseline (as a PDDL2.1 planner): nominal durations, no flexibility, the first plan
  // of a depth-first search, whatever `strategy` says.
  bool fixed_durations = false;
  std::uint64_t seed = 1;
  // Stop once the makespan is proven within this fraction of the lower bound (0: proven optimal).
  double stop_gap = 0.0;
  // A plan to start from (its workers' timelines; e.g. the plan being replanned): the search's first plan
  // keeps its allocation and order wherever they are still valid, and the search improves on it. FEASIBLE
  // and FIXED_DURATION do not optimize: they return that plan itself when it is still valid (a repair),
  // and search from scratch for their first plan only when it is not.
  std::optional<model::ProcessPlan> warm_start;
};

struct ProcessPlanningResult {
  model::ProcessPlan plan;
  std::vector<timeline::Estimate> pareto_front;
  double lower_bound_s = 0.0;
  std::int64_t nodes_expanded = 0;
  std::int64_t nodes_generated = 0;
  double planning_time_s = 0.0;
  bool search_complete = false;  // the plan is proven optimal: lower_bound_s equals its makespan
};

// INVALID_ARGUMENT / FAILED_PRECONDITION from ValidateProcessModel; DEADLINE_EXCEEDED when the budget ran
// out before any plan, CANCELLED when cancelled first; FAILED_PRECONDITION when no plan exists.
absl::StatusOr<ProcessPlanningResult> PlanProcess(const model::ProcessModel& model,
                                                  const ProcessPlanningOptions& options,
                                                  const Termination& termination);

}  // namespace tandem::process
