#pragma once
// PlanProcess in the core: validates a process model, compiles it for the timeline planner, searches
// with the chosen strategy under a budget, and returns the decoded plan with its objectives, the Pareto
// front found, a lower bound and statistics. Baselines (FEASIBLE, FIXED_DURATION) are strategies here.

#include <cstdint>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/process_model.h"
#include "core/timeline/planner.h"

namespace tandem::process {

enum class ProcessStrategy {
  kOptimized,      // Pareto best-first (focal on makespan, synergy first)
  kDepthFirst,
  kHrBalancing,
  kWeightedAStar,
  kFeasible,       // baseline: a random feasible plan (random allocation and order)
  kFixedDuration,  // baseline: nominal durations, no flexibility, first plan (as a PDDL2.1 planner)
};

struct ProcessPlanningOptions {
  ProcessStrategy strategy = ProcessStrategy::kOptimized;
  std::uint64_t seed = 1;
  // Stop once the makespan is proven within this fraction of the lower bound (0: proven optimal).
  double stop_gap = 0.0;
  // A plan to start from (its workers' timelines; e.g. the plan being replanned): the search's first plan
  // keeps its allocation and order wherever they are still valid, and the search improves on it.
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
                                                  const timeline::Termination& termination);

}  // namespace tandem::process
