#include "core/model/process_validation.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <tuple>
#include <string>
#include <vector>

#include "core/common/quote.h"
#include "core/common/str_cat.h"
#include "core/model/process_bounds.h"
#include "core/model/scene_validation.h"

namespace tandem::model {
namespace {

absl::Status Invalid(const std::string& field, const std::string& what) {
  return absl::InvalidArgumentError(StrCat(field, ": ", what));
}

absl::Status CheckSeconds(double value, const std::string& field, bool allow_zero) {
  if (std::isfinite(value) && (value > 0.0 || (allow_zero && value == 0.0)) && value <= kMaxDuration_s) {
    return absl::OkStatus();
  }
  return Invalid(field, StrCat(value, allow_zero ? " must be a duration >= 0" : " must be a duration > 0", " and <= ",
                               kMaxDuration_s, " s"));
}

// A precedence cycle as "a -> b -> a", found by depth-first search over task and target ids; a target
// also stands before and after its own tasks, so a cycle through a target's tasks counts.
std::vector<std::string> FindPrecedenceCycle(const ProcessModel& model) {
  std::map<std::string, std::vector<std::string>> successors;
  for (const auto& precedence : model.precedences) successors[precedence.before].push_back(precedence.after);
  for (const auto& target : model.targets) {
    // Tasks inherit their target's ordering: before(target) -> task and task -> after(target).
    for (const auto& precedence : model.precedences) {
      if (precedence.after == target.id) {
        for (const auto& task : target.task_ids) successors[precedence.before].push_back(task);
      }
      if (precedence.before == target.id) {
        for (const auto& task : target.task_ids) successors[task].push_back(precedence.after);
      }
    }
  }
  std::map<std::string, int> state;  // 0 new, 1 on the stack, 2 done
  std::vector<std::string> stack;
  std::vector<std::string> cycle;
  std::function<bool(const std::string&)> visit = [&](const std::string& id) {
    state[id] = 1;
    stack.push_back(id);
    for (const auto& next : successors[id]) {
      if (state[next] == 1) {
        auto begin = std::find(stack.begin(), stack.end(), next);
        cycle.assign(begin, stack.end());
        cycle.push_back(next);
        return true;
      }
      if (state[next] == 0 && visit(next)) return true;
    }
    stack.pop_back();
    state[id] = 2;
    return false;
  };
  for (const auto& [id, unused] : successors) {
    if (state[id] == 0 && visit(id)) return cycle;
  }
  return {};
}

absl::Status ValidateWorkers(const ProcessModel& model, std::map<std::string, WorkerKind>& kinds) {
  if (model.workers.empty()) return Invalid("workers", "no worker given");
  for (size_t w = 0; w < model.workers.size(); ++w) {
    const Worker& worker = model.workers[w];
    const std::string field = StrCat("workers[", w, "]");
    if (auto s = ValidateId(worker.id, field + ".id"); !s.ok()) return s;
    if (worker.kind == WorkerKind::kUnspecified) return Invalid(field + ".kind", "must be set (HUMAN or ROBOT)");
    if (!kinds.emplace(worker.id, worker.kind).second) {
      return Invalid(field + ".id", StrCat(Quoted(worker.id), " appears twice"));
    }
  }
  return absl::OkStatus();
}

// What the checks of one part of a model learn for the checks of the next.
struct ModelIndex {
  std::map<std::string, WorkerKind> worker_kinds;
  std::map<std::string, std::set<std::string>> allowed_workers;  // task id -> workers that may do it
  std::map<std::string, std::string> target_of_task;
  std::set<std::string> target_ids;
};

absl::Status CheckCounts(const ProcessModel& model) {
  for (auto [count, cap, field] : {std::tuple{model.tasks.size(), kMaxTasks, "tasks"},
                                   std::tuple{model.workers.size(), kMaxWorkers, "workers"},
                                   std::tuple{model.precedences.size(), kMaxPrecedences, "precedences"},
                                   std::tuple{model.synergy.size(), kMaxSynergyEntries, "synergy"}}) {
    if (count > cap) return Invalid(field, StrCat(count, " of them; a model holds at most ", cap));
  }
  return absl::OkStatus();
}

absl::Status ValidateTasks(const ProcessModel& model, ModelIndex& index) {
  for (size_t t = 0; t < model.tasks.size(); ++t) {
    const Task& task = model.tasks[t];
    const std::string field = StrCat("tasks[", t, "]");
    if (auto s = ValidateId(task.id, field + ".id"); !s.ok()) return s;
    if (index.allowed_workers.count(task.id)) return Invalid(field + ".id", StrCat(Quoted(task.id), " appears twice"));
    auto& allowed = index.allowed_workers[task.id];
    for (size_t d = 0; d < task.durations.size(); ++d) {
      const TaskDuration& duration = task.durations[d];
      const std::string duration_field = StrCat(field, ".durations[", d, "]");
      if (!index.worker_kinds.count(duration.worker_id)) {
        return Invalid(duration_field + ".worker_id", StrCat(Quoted(duration.worker_id), " names no worker"));
      }
      if (!allowed.insert(duration.worker_id).second) {
        return Invalid(duration_field + ".worker_id", StrCat(Quoted(duration.worker_id), " appears twice"));
      }
      if (auto s = CheckSeconds(duration.nominal_s, duration_field + ".nominal_s", false); !s.ok()) return s;
      if (auto s = CheckSeconds(duration.delta_s, duration_field + ".delta_s", true); !s.ok()) return s;
      if (duration.delta_s > duration.nominal_s) {
        return Invalid(duration_field + ".delta_s", StrCat(duration.delta_s, " exceeds nominal_s ", duration.nominal_s,
                                                           " (a duration cannot go below 0)"));
      }
    }
  }
  return absl::OkStatus();
}

// Every task in exactly one target.
absl::Status ValidateTargets(const ProcessModel& model, ModelIndex& index) {
  for (size_t g = 0; g < model.targets.size(); ++g) {
    const Target& target = model.targets[g];
    const std::string field = StrCat("targets[", g, "]");
    if (auto s = ValidateId(target.id, field + ".id"); !s.ok()) return s;
    if (index.allowed_workers.count(target.id) || !index.target_ids.insert(target.id).second) {
      return Invalid(field + ".id", StrCat(Quoted(target.id), " is already the id of a task or target"));
    }
    if (target.task_ids.empty()) return Invalid(field + ".task_ids", "a target needs at least one task");
    for (size_t i = 0; i < target.task_ids.size(); ++i) {
      const std::string& task = target.task_ids[i];
      const std::string task_field = StrCat(field, ".task_ids[", i, "]");
      if (!index.allowed_workers.count(task)) return Invalid(task_field, StrCat(Quoted(task), " names no task"));
      if (auto [it, inserted] = index.target_of_task.emplace(task, target.id); !inserted) {
        return Invalid(task_field, StrCat(Quoted(task), " already belongs to target ", Quoted(it->second)));
      }
    }
  }
  for (const Task& task : model.tasks) {
    if (!index.target_of_task.count(task.id)) {
      return Invalid("tasks", StrCat("task ", Quoted(task.id), " belongs to no target"));
    }
  }
  return absl::OkStatus();
}

absl::Status ValidatePrecedencesAndReleases(const ProcessModel& model, const ModelIndex& index) {
  for (size_t p = 0; p < model.precedences.size(); ++p) {
    const Precedence& precedence = model.precedences[p];
    const std::string field = StrCat("precedences[", p, "]");
    for (const auto& [end, id] : {std::pair{".before", &precedence.before}, {".after", &precedence.after}}) {
      if (!index.allowed_workers.count(*id) && !index.target_ids.count(*id)) {
        return Invalid(field + end, StrCat(Quoted(*id), " names no task or target"));
      }
    }
    if (auto s = CheckSeconds(precedence.min_gap_s, field + ".min_gap_s", true); !s.ok()) return s;
  }
  std::set<std::string> released;
  for (size_t r = 0; r < model.releases.size(); ++r) {
    const Release& release = model.releases[r];
    const std::string field = StrCat("releases[", r, "]");
    if (!index.allowed_workers.count(release.task_id)) {
      return Invalid(field + ".task_id", StrCat(Quoted(release.task_id), " names no task"));
    }
    if (!released.insert(release.task_id).second) {
      return Invalid(field + ".task_id", StrCat(Quoted(release.task_id), " is released twice"));
    }
    if (auto s = CheckSeconds(release.earliest_start_s, field + ".earliest_start_s", true); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status ValidateSynergy(const ProcessModel& model, const ModelIndex& index) {
  for (size_t e = 0; e < model.synergy.size(); ++e) {
    const SynergyEntry& entry = model.synergy[e];
    const std::string field = StrCat("synergy[", e, "]");
    for (const auto& [end, id] :
         {std::pair{".robot_task_id", &entry.robot_task_id}, {".human_task_id", &entry.human_task_id}}) {
      if (!index.allowed_workers.count(*id)) return Invalid(field + end, StrCat(Quoted(*id), " names no task"));
    }
    if (!std::isfinite(entry.extra_s)) return Invalid(field + ".extra_s", StrCat(entry.extra_s, " is not finite"));
  }
  // Each entry becomes one overlap cost per (robot, human) pair of workers who may do its two tasks: the
  // planner's domain grows with their number, which is the cap, not the entries'.
  std::size_t synergy_pairs = 0;
  {
    std::map<std::string, std::pair<std::size_t, std::size_t>> robots_and_humans;  // task id -> who may do it
    for (const auto& [task, workers] : index.allowed_workers) {
      auto& counts = robots_and_humans[task];
      for (const std::string& worker : workers) {
        (index.worker_kinds.at(worker) == WorkerKind::kRobot ? counts.first : counts.second) += 1;
      }
    }
    for (const SynergyEntry& entry : model.synergy) {
      synergy_pairs += robots_and_humans.at(entry.robot_task_id).first * robots_and_humans.at(entry.human_task_id).second;
    }
  }
  if (synergy_pairs > kMaxSynergyPairs) {
    return Invalid("synergy", StrCat(model.synergy.size(), " entries make ", synergy_pairs,
                                     " (robot, human) pairs of workers who may do their tasks; a model makes at most ",
                                     kMaxSynergyPairs));
  }
  return absl::OkStatus();
}

// The tasks already under way when a model is replanned, each on the one worker it may have.
absl::Status ValidateRunning(const ProcessModel& model, const ModelIndex& index) {
  std::set<std::string> running_workers;
  std::set<std::string> running_tasks;
  for (size_t r = 0; r < model.running.size(); ++r) {
    const RunningTask& running = model.running[r];
    const std::string field = StrCat("running[", r, "]");
    auto allowed = index.allowed_workers.find(running.task_id);
    if (allowed == index.allowed_workers.end()) {
      return Invalid(field + ".task_id", StrCat(Quoted(running.task_id), " names no task"));
    }
    if (allowed->second.size() != 1 || !allowed->second.count(running.worker_id)) {
      return Invalid(field + ".worker_id", StrCat(Quoted(running.worker_id), " must be the only worker in task ",
                                                  Quoted(running.task_id), "'s durations"));
    }
    if (!running_tasks.insert(running.task_id).second) {
      return Invalid(field + ".task_id", StrCat(Quoted(running.task_id), " appears twice"));
    }
    if (!running_workers.insert(running.worker_id).second) {
      return Invalid(field + ".worker_id", StrCat(Quoted(running.worker_id), " runs two tasks at once"));
    }
  }
  return absl::OkStatus();
}

// A well-formed model that cannot be planned.
absl::Status CheckPlannable(const ProcessModel& model) {
  for (const Task& task : model.tasks) {
    if (task.durations.empty()) {
      return absl::FailedPreconditionError(StrCat("task ", Quoted(task.id), " has no worker that may do it"));
    }
  }
  if (auto cycle = FindPrecedenceCycle(model); !cycle.empty()) {
    std::string path;
    for (const auto& id : cycle) path += (path.empty() ? "" : " -> ") + id;
    return absl::FailedPreconditionError(StrCat("precedence cycle: ", path));
  }
  if (model.max_process_time_s > 0.0) {
    const MakespanLowerBound bound = ComputeMakespanLowerBound(model);
    if (bound.value_s() > model.max_process_time_s) {
      return absl::FailedPreconditionError(
          StrCat("max_process_time_s ", model.max_process_time_s, " is below the makespan lower bound ",
                 bound.value_s(), " s (", bound.critical_path_s >= bound.load_s ? "critical path" : "worker loads",
                 "): the tasks do not fit in the horizon"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateProcessModel(const ProcessModel& model) {
  ModelIndex index;
  if (auto s = CheckCounts(model); !s.ok()) return s;
  if (auto s = ValidateWorkers(model, index.worker_kinds); !s.ok()) return s;
  if (auto s = ValidateTasks(model, index); !s.ok()) return s;
  if (auto s = ValidateTargets(model, index); !s.ok()) return s;
  if (auto s = ValidatePrecedencesAndReleases(model, index); !s.ok()) return s;
  if (auto s = ValidateSynergy(model, index); !s.ok()) return s;
  if (auto s = CheckSeconds(model.max_process_time_s, "max_process_time_s", true); !s.ok()) return s;
  if (auto s = ValidateRunning(model, index); !s.ok()) return s;
  return CheckPlannable(model);
}

namespace {

absl::Status CheckPlanTime(double value, const std::string& field) {
  if (std::isfinite(value) && value >= 0.0 && value <= kMaxPlanTime_s) return absl::OkStatus();
  return Invalid(field, StrCat(value, " must be a time in [0, ", kMaxPlanTime_s, "] s"));
}

absl::Status CheckPlanInterval(const TimeInterval& interval, const std::string& field) {
  if (auto s = CheckPlanTime(interval.lower_s, field + ".lower_s"); !s.ok()) return s;
  // An open window (a model without max_process_time_s) ends at +infinity.
  const bool open = interval.upper_s == std::numeric_limits<double>::infinity();
  if (!open) {
    if (auto s = CheckPlanTime(interval.upper_s, field + ".upper_s"); !s.ok()) return s;
  }
  if (interval.lower_s > interval.upper_s) {
    return Invalid(field, StrCat("[", interval.lower_s, ", ", interval.upper_s, "] is not an interval (lower > upper)"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateProcessPlan(const ProcessPlan& plan) {
  if (auto s = CheckPlanTime(plan.makespan_s, "plan.objectives.makespan_s"); !s.ok()) return s;
  if (!std::isfinite(plan.synergy_s) || std::abs(plan.synergy_s) > kMaxPlanTime_s) {
    return Invalid("plan.objectives.synergy_s", StrCat(plan.synergy_s, " must be finite, at most ", kMaxPlanTime_s));
  }
  for (size_t l = 0; l < plan.timelines.size(); ++l) {
    const PlannedTimeline& timeline = plan.timelines[l];
    for (size_t k = 0; k < timeline.tokens.size(); ++k) {
      const PlannedToken& token = timeline.tokens[k];
      const std::string field = StrCat("plan.timelines[", l, "].tokens[", k, "]");
      if (auto s = CheckPlanInterval(token.start, field + ".start"); !s.ok()) return s;
      if (auto s = CheckPlanInterval(token.end, field + ".end"); !s.ok()) return s;
      if (auto s = CheckPlanInterval(token.duration, field + ".duration"); !s.ok()) return s;
      if (auto s = CheckPlanTime(token.expected_start_s, field + ".expected_start_s"); !s.ok()) return s;
      if (auto s = CheckPlanTime(token.expected_end_s, field + ".expected_end_s"); !s.ok()) return s;
      if (token.expected_start_s > token.expected_end_s) {
        return Invalid(field, StrCat("expected_start_s ", token.expected_start_s, " is after expected_end_s ",
                                     token.expected_end_s));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace tandem::model
