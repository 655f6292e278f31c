#include "core/process/process_planner.h"

#include <algorithm>

#include "core/common/str_cat.h"
#include "core/model/process_bounds.h"
#include "core/model/process_validation.h"
#include "core/process/process_compiler.h"

namespace tandem::process {
namespace {

timeline::PlannerOptions SearchOptions(const ProcessPlanningOptions& options) {
  timeline::PlannerOptions search;
  search.seed = options.seed;
  search.stop_gap = options.stop_gap;
  if (options.warm_start) {
    // Worker timelines are the state variables named by the worker ids; their values by the task ids.
    timeline::PlanHint hint;
    for (const model::PlannedTimeline& timeline : options.warm_start->timelines) {
      if (timeline.worker_id.empty()) continue;
      for (size_t k = 0; k < timeline.tokens.size(); ++k) {
        hint.timeline_of_value[timeline.tokens[k].value] = timeline.worker_id;
        hint.rank_of_value[timeline.tokens[k].value] = static_cast<int>(k);
      }
    }
    search.hint = std::move(hint);
  }
  search.strategy = options.fixed_durations ? timeline::Strategy::kDepthFirst : options.strategy;
  search.first_solution_only = options.fixed_durations || options.strategy == timeline::Strategy::kFeasible;
  return search;
}

// FAILED_PRECONDITION when max_process_time_s is shorter than a chain of tasks takes when its workers take
// their longest durations: every plan would promise a bound that nobody can keep.
absl::Status CheckHorizonCanBeGuaranteed(const model::ProcessModel& model) {
  if (model.max_process_time_s <= 0.0) return absl::OkStatus();
  const model::ChainBound chain = model::ComputeGuaranteedCriticalPath(model);
  if (chain.finish_s <= model.max_process_time_s + temporal::kTimeTolerance) return absl::OkStatus();
  std::string durations;
  for (const model::Task& task : model.tasks) {
    if (task.id != chain.last_task_id) continue;
    for (const model::TaskDuration& d : task.durations) {
      durations += StrCat(durations.empty() ? "" : ", ", d.worker_id, " ", d.nominal_s, " +/- ", d.delta_s, " s");
    }
  }
  return absl::FailedPreconditionError(StrCat(
      "max_process_time_s ", model.max_process_time_s, " cannot be guaranteed: task ", chain.last_task_id, " (",
      durations, ") may end at ", chain.finish_s,
      " s when its workers and those of the tasks before it take their longest durations, so every plan "
      "would squeeze a duration bound that the workers need not keep"));
}

}  // namespace

absl::StatusOr<ProcessPlanningResult> PlanProcess(const model::ProcessModel& model,
                                                  const ProcessPlanningOptions& options,
                                                  const Termination& termination) {
  if (auto status = model::ValidateProcessModel(model); !status.ok()) return status;
  CompileOptions compile;
  compile.fixed_durations = options.fixed_durations;
  if (!compile.fixed_durations) {
    if (auto status = CheckHorizonCanBeGuaranteed(model); !status.ok()) return status;
  }
  const CompiledProcess compiled = CompileProcess(model, compile);
  auto searched = timeline::Solve(compiled.domain, SearchOptions(options), termination);
  if (!searched.ok()) return searched.status();
  timeline::PlanResult& found = *searched;
  switch (found.status) {
    case timeline::PlannerStatus::kTimeout:
      return absl::DeadlineExceededError(StrCat("no plan within the budget (", found.nodes_expanded,
                                                " nodes expanded in ", found.planning_time_s, " s)"));
    case timeline::PlannerStatus::kCancelled:
      return absl::CancelledError("process planning cancelled before a plan was found");
    case timeline::PlannerStatus::kInfeasible:
      if (!found.controllability_conflict.empty()) {
        return absl::FailedPreconditionError(
            StrCat("no plan can guarantee every worker's duration bounds (search exhausted after ", found.nodes_expanded,
                   " nodes); for example: ", found.controllability_conflict));
      }
      return absl::FailedPreconditionError(
          StrCat("no plan satisfies the model's constraints (search exhausted after ", found.nodes_expanded,
                 " nodes); check the precedences against max_process_time_s ", model.max_process_time_s));
    case timeline::PlannerStatus::kExactSolution:
    case timeline::PlannerStatus::kApproximateSolution:
      break;
  }
  ProcessPlanningResult result;
  result.plan = DecodePlan(compiled, *found.best, found.best_estimate);
  result.pareto_front = std::move(found.pareto_front);
  result.lower_bound_s = std::max(found.lower_bound, model::ComputeMakespanLowerBound(model).value_s());
  result.lower_bound_s = std::min(result.lower_bound_s, result.plan.makespan_s);
  result.nodes_expanded = found.nodes_expanded;
  result.nodes_generated = found.nodes_generated;
  result.planning_time_s = found.planning_time_s;
  // Proven optimal by the search or by the model's own bound.
  result.search_complete = found.status == timeline::PlannerStatus::kExactSolution ||
                           result.lower_bound_s >= result.plan.makespan_s - temporal::kTimeTolerance;
  return result;
}

}  // namespace tandem::process
