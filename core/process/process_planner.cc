#include "core/process/process_planner.h"

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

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
        hint.start_of_value[timeline.tokens[k].value] = timeline.tokens[k].expected_start_s;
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

namespace {

// The search proper, on a validated model whose allocation is as the caller wants it searched.
absl::StatusOr<ProcessPlanningResult> Search(const model::ProcessModel& model, const ProcessPlanningOptions& options,
                                             const Termination& termination);

// `model` with each task that a human or another worker may do given to one side: how many go to the
// humans drawn uniformly in [0, their number], which ones at random (seeded). None such: nullopt.
std::optional<model::ProcessModel> DrawFeasibleAllocation(const model::ProcessModel& model, std::uint64_t seed) {
  std::set<std::string> humans;
  for (const model::Worker& worker : model.workers) {
    if (worker.kind == model::WorkerKind::kHuman) humans.insert(worker.id);
  }
  std::set<std::string> running;
  for (const model::RunningTask& task : model.running) running.insert(task.task_id);
  // The tasks a human or another worker may do: the rest are the human's, or not, by the model alone.
  std::vector<size_t> shared;
  for (size_t t = 0; t < model.tasks.size(); ++t) {
    const auto& durations = model.tasks[t].durations;
    const auto by_human = std::count_if(durations.begin(), durations.end(), [&](const auto& d) { return humans.count(d.worker_id) > 0; });
    if (by_human > 0 && by_human < static_cast<long>(durations.size()) && !running.count(model.tasks[t].id)) {
      shared.push_back(t);
    }
  }
  if (shared.empty()) return std::nullopt;
  std::mt19937_64 random(seed ^ 0xfea51b1eULL);
  const size_t to_humans = std::uniform_int_distribution<size_t>(0, shared.size())(random);
  std::shuffle(shared.begin(), shared.end(), random);
  model::ProcessModel drawn = model;
  for (size_t i = 0; i < shared.size(); ++i) {
    const bool human = i < to_humans;
    std::erase_if(drawn.tasks[shared[i]].durations,
                  [&](const model::TaskDuration& d) { return humans.count(d.worker_id) > 0 ? !human : human; });
  }
  return drawn;
}

}  // namespace

absl::StatusOr<ProcessPlanningResult> PlanProcess(const model::ProcessModel& model,
                                                  const ProcessPlanningOptions& options,
                                                  const Termination& termination) {
  if (auto status = model::ValidateProcessModel(model); !status.ok()) return status;
  // The FEASIBLE baseline's first plan: its human share drawn uniformly over what the allocation allows,
  // then the order at random (the search's shuffled first solution). A replan repairs the plan it is
  // given instead (warm start: its allocation kept).
  if (options.strategy == timeline::Strategy::kFeasible && !options.fixed_durations && !options.warm_start) {
    if (std::optional<model::ProcessModel> drawn = DrawFeasibleAllocation(model, options.seed)) {
      auto planned = Search(*drawn, options, termination);
      if (planned.ok()) {
        // The bound is the model's, not the drawn allocation's (which shuts out better plans).
        planned->lower_bound_s =
            std::min(model::ComputeMakespanLowerBound(model).value_s(), planned->plan.makespan_s);
        planned->search_complete = planned->lower_bound_s >= planned->plan.makespan_s - temporal::kTimeTolerance;
        return planned;
      }
      // A drawn allocation that breaks the horizon: the search draws one task at a time instead.
      if (!absl::IsFailedPrecondition(planned.status())) return planned;
    }
  }
  return Search(model, options, termination);
}

namespace {

absl::StatusOr<ProcessPlanningResult> Search(const model::ProcessModel& model, const ProcessPlanningOptions& options,
                                             const Termination& termination) {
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

}  // namespace

}  // namespace tandem::process
