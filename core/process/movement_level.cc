#include "core/process/movement_level.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "core/common/str_cat.h"
#include "core/model/process_bounds.h"
#include "core/process/process_compiler.h"

namespace tandem::process {
namespace {

// One worker value of the movement-level domain: which task, worker and cube it stands for.
struct Movement {
  std::string task;
  std::string worker;
  std::string cube;
  double nominal = 0.0;
  double delta = 0.0;
};

// The rules of a task-level mosaic domain rewritten at the movement level: each task rule gets one
// alternative per (allowed worker, matching free cube), and each free cube a variable that keeps it to
// one movement.
struct MovementDomain {
  MovementDomain(const model::Scene& of_scene, const MosaicModelOptions& options, CompiledProcess& compiled)
      : scene(of_scene), mosaic(options), domain(compiled.domain) {
    for (const auto& object : scene.objects) {
      if (object.state != model::ObjectState::kFree) continue;
      cube_variable[object.id] = static_cast<int>(domain.state_variables.size());
      timeline::StateVariable cube{StrCat("cube ", object.id), {timeline::Value{"used"}}, false, 1};
      domain.state_variables.push_back(std::move(cube));
    }
    for (size_t w = 0; w < compiled.worker_ids.size(); ++w) {
      worker_variable[compiled.worker_ids[w]] = compiled.worker_variables[w];
    }
    movements.resize(domain.state_variables.size());
  }

  // Replaces the alternatives of `rule`, the rule of `task` in `slot`, by its movements. What the task's
  // token counts before its movement is chosen is the least of them (as the compiler does over workers),
  // so the expected schedule stays a bound.
  void SetMovements(timeline::SynchronizationRule& rule, const model::Task& task, const model::Slot& slot) {
    rule.alternatives.clear();
    double least_movement = std::numeric_limits<double>::infinity();
    for (const auto& duration : task.durations) {
      const int sv = worker_variable.at(duration.worker_id);
      const bool robot = duration.worker_id == "robot";
      const auto& worker_value = domain.state_variables[sv].values;
      const model::Controllability controllability = std::find_if(
          worker_value.begin(), worker_value.end(), [&](const timeline::Value& v) { return v.name == task.id; })->controllability;
      for (const auto& object : scene.objects) {
        if (object.state != model::ObjectState::kFree || !model::HasAllTags(object.tags, slot.required_tags)) continue;
        const double nominal = robot ? mosaic.robot_duration(object, slot) : mosaic.human_duration(object, slot);
        if (!std::isfinite(nominal)) continue;
        const double delta = nominal * (robot ? mosaic.robot_uncertainty : mosaic.human_uncertainty);
        timeline::Value value;
        value.name = task.id;
        value.expected_duration = nominal;
        value.duration = {nominal - delta, nominal + delta};
        value.controllability = controllability;
        const int index = static_cast<int>(domain.state_variables[sv].values.size());
        domain.state_variables[sv].values.push_back(value);
        movements[sv].resize(static_cast<size_t>(index) + 1);
        movements[sv][index] = {task.id, duration.worker_id, object.id, nominal, delta};
        rule.alternatives.push_back({{{{sv, index}, timeline::Relation::kEquals},
                                      {{cube_variable.at(object.id), 0}, timeline::Relation::kEquals}}});
        ++alternatives;
        least_movement = std::min(least_movement, nominal);
      }
    }
    domain.state_variables[rule.trigger.state_variable].values[rule.trigger.value].expected_duration =
        std::isfinite(least_movement) ? least_movement : 0.0;
  }

  // The realized model: each task at the duration of the movement `plan` chose, and the cube it moves.
  void Realize(const timeline::PartialPlan& plan, const model::ProcessModel& task_model,
               MovementLevelResult& result) const {
    result.realized_model = task_model;
    for (const timeline::Token& token : plan.tokens()) {
      const auto& chosen = movements[token.value.state_variable];
      if (static_cast<size_t>(token.value.value) >= chosen.size() || chosen[token.value.value].task.empty()) continue;
      const Movement& movement = chosen[token.value.value];
      result.cube_of_task[movement.task] = movement.cube;
      for (auto& task : result.realized_model.tasks) {
        if (task.id != movement.task) continue;
        for (auto& duration : task.durations) {
          if (duration.worker_id == movement.worker) {
            duration.nominal_s = movement.nominal;
            duration.delta_s = movement.delta;
          }
        }
      }
    }
  }

  const model::Scene& scene;
  const MosaicModelOptions& mosaic;
  timeline::Domain& domain;
  std::map<std::string, int> cube_variable;
  std::map<std::string, int> worker_variable;
  std::vector<std::vector<Movement>> movements;  // per state variable, per value: the movement it stands for
  int alternatives = 0;
};

}  // namespace

absl::StatusOr<MovementLevelResult> PlanMovementLevel(const model::Scene& scene, const MosaicModelOptions& mosaic,
                                                      const ProcessPlanningOptions& options,
                                                      const Termination& termination) {
  auto base = BuildMosaicModel(scene, mosaic);
  if (!base.ok()) return base.status();
  model::ProcessModel task_model = *std::move(base);
  task_model.synergy.clear();
  CompiledProcess compiled = CompileProcess(task_model);
  timeline::Domain& domain = compiled.domain;
  domain.overlap_costs.clear();

  std::map<std::string, const model::Slot*> slot_of_task;
  for (const auto& slot : scene.slots) slot_of_task[MosaicTaskId(slot.label)] = &slot;
  MovementDomain movements(scene, mosaic, compiled);
  for (auto& rule : domain.rules) {
    const timeline::Value& trigger = domain.value(rule.trigger);
    auto slot = slot_of_task.find(trigger.name);
    if (slot == slot_of_task.end()) continue;  // a production rule
    const model::Task& task = *std::find_if(task_model.tasks.begin(), task_model.tasks.end(),
                                            [&](const model::Task& t) { return t.id == trigger.name; });
    movements.SetMovements(rule, task, *slot->second);
  }
  MovementLevelResult result;
  result.alternatives = movements.alternatives;

  timeline::PlannerOptions search;
  search.strategy = timeline::Strategy::kOptimized;
  search.seed = options.seed;
  search.stop_gap = options.stop_gap;
  auto found = timeline::Solve(domain, search, termination);
  if (!found.ok()) return found.status();
  if (!found->best) {
    return found->status == timeline::PlannerStatus::kInfeasible
               ? absl::FailedPreconditionError("no movement-level plan: the cubes do not cover the slots")
               : absl::DeadlineExceededError(StrCat("no movement-level plan within the budget (", found->nodes_expanded,
                                                    " nodes expanded over ", result.alternatives, " alternatives)"));
  }
  movements.Realize(*found->best, task_model, result);
  ProcessPlanningResult& planning = result.planning;
  planning.plan = DecodePlan(compiled, *found->best, found->best_estimate);
  // The cubes' variables only keep each cube to one movement; the plan shows the workers and targets.
  std::erase_if(planning.plan.timelines, [](const model::PlannedTimeline& t) { return t.state_variable.rfind("cube ", 0) == 0; });
  planning.pareto_front = found->pareto_front;
  planning.lower_bound_s = std::min(found->lower_bound, planning.plan.makespan_s);
  planning.nodes_expanded = found->nodes_expanded;
  planning.nodes_generated = found->nodes_generated;
  planning.planning_time_s = found->planning_time_s;
  planning.search_complete = found->status == timeline::PlannerStatus::kExactSolution;
  return result;
}

}  // namespace tandem::process
