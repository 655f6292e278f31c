#pragma once
// Lower bounds on the expected process time (makespan) of a process model, from nominal durations. They
// hold for every plan, so the planner reports its gap to them and infeasible horizons are caught early.

#include <string>

#include "absl/status/statusor.h"
#include "core/model/process_model.h"

namespace tandem::model {

struct MakespanLowerBound {
  // Longest chain of precedences, each task at its fastest worker's nominal duration (with the gaps).
  double critical_path_s = 0.0;
  // The workers' loads: the optimum of the linear relaxation of the allocation (tasks may be split
  // between workers), exact for two workers and the average-load bound for more.
  double load_s = 0.0;
  double value_s() const { return critical_path_s > load_s ? critical_path_s : load_s; }
};

// Assumes a model that passed ValidateProcessModel (known ids, acyclic precedences).
MakespanLowerBound ComputeMakespanLowerBound(const ProcessModel& model);

// A chain of precedences: when its last task ends at the earliest.
struct ChainBound {
  double finish_s = 0.0;
  std::string last_task_id;  // empty for a model without tasks
};

// The longest chain of precedences with each task at the least upper bound of its workers' durations
// (nominal + delta; nominal - delta for a controllable worker, whose duration the plan chooses): no plan
// can promise an earlier end of that chain, since every other worker may take its upper bound. A horizon
// below it squeezes some duration in every plan. Assumes a validated model.
ChainBound ComputeGuaranteedCriticalPath(const ProcessModel& model);

// The exact optimum of the expected makespan (every task at its nominal duration, as early as its worker
// and predecessors allow) over every allocation and every order of each worker's tasks, among the plans
// whose durations can all be guaranteed: with every worker taking its longest duration (nominal + delta;
// with `fixed_durations`, nominal), every task still ends within max_process_time_s. A branch and bound
// over the schedules, independent of the timeline planner, so for small models: the reference that the
// planner's optimality and bounds are tested against. FAILED_PRECONDITION when no plan can be
// guaranteed; INVALID_ARGUMENT for more than 12 tasks or more schedules than it enumerates. Assumes a
// validated model.
absl::StatusOr<double> ExhaustiveMakespanOptimum(const ProcessModel& model, bool fixed_durations = false);

}  // namespace tandem::model
