#pragma once
// Compiles a process model into a timeline planning domain (the paper's model of a collaborative
// process) and decodes a plan of that domain back into per-worker flexible timelines:
//   - a production variable whose values are the targets (goals: every target once);
//   - one variable per target whose values are its tasks: a target's token requires a token of each of
//     its tasks during it;
//   - one exclusive behaviour variable per worker whose values are the tasks F allows it, with the
//     worker's duration interval and controllability: a task's token requires, as alternatives, a token
//     of the same task on one allowed worker's timeline at the same time (equals);
//   - a running task before every other task of its worker (value orderings on that worker's variable);
//   - precedences as orderings, the synergy matrix as overlap costs between robot and human values (a
//     blocking entry as an exclusion of the two values instead, or as an ordering after the one of them
//     under way), the maximum process time as the horizon.

#include <map>
#include <string>
#include <vector>

#include "core/model/process_model.h"
#include "core/timeline/domain.h"
#include "core/timeline/partial_plan.h"

namespace tandem::process {

struct CompileOptions {
  // Nominal durations with no flexibility and every worker controllable: how a PDDL2.1 planner with
  // durative actions sees the process (the FIXED_DURATION baseline).
  bool fixed_durations = false;
};

struct CompiledProcess {
  timeline::Domain domain;
  int production_variable = 0;
  std::vector<int> target_variables;  // per model.targets
  std::vector<int> worker_variables;  // per model.workers
  std::vector<model::Controllability> worker_controllability;
  std::vector<std::string> worker_ids;
};

// Assumes a model that passed ValidateProcessModel.
CompiledProcess CompileProcess(const model::ProcessModel& model, const CompileOptions& options = {});

// The plan's timelines: the production, each target, each worker (tokens in expected start order), with
// the windows the plan's temporal network allows and the expected schedule.
model::ProcessPlan DecodePlan(const CompiledProcess& compiled, const timeline::PartialPlan& plan,
                              const timeline::Estimate& estimate);

}  // namespace tandem::process
