#include "core/process/process_compiler.h"

#include <algorithm>
#include <map>
#include <set>
#include <utility>
#include <vector>

namespace tandem::process {
namespace {

using timeline::ValueRef;

// A non-exclusive variable's value that only groups other tokens: any duration, nothing expected.
timeline::Value GroupValue(const std::string& name) {
  timeline::Value value;
  value.name = name;
  return value;
}

// One compilation: the domain as it grows, and where each target, task and worker went in it.
class Compiler {
 public:
  Compiler(const model::ProcessModel& model, const CompileOptions& options) : model_(model), options_(options) {
    out_.domain.horizon = model.max_process_time_s > 0.0 ? model.max_process_time_s : temporal::kInfinity;
    for (size_t w = 0; w < model.workers.size(); ++w) worker_index_[model.workers[w].id] = w;
    worker_value_.resize(model.workers.size());
    for (const model::Task& task : model.tasks) {
      const auto least = std::min_element(task.durations.begin(), task.durations.end(),
                                          [](const auto& a, const auto& b) { return a.nominal_s < b.nominal_s; });
      least_nominal_[task.id] = least != task.durations.end() ? least->nominal_s : 0.0;
    }
  }

  CompiledProcess Run() && {
    AddTargets();
    AddWorkers();
    AddTaskAlternatives();
    AddReleases();
    PutRunningTasksFirst();
    AddPrecedences();
    AddSynergy();
    return std::move(out_);
  }

 private:
  // The production variable, one value per target, and per target a variable of its tasks.
  void AddTargets() {
    out_.production_variable = 0;
    domain_.state_variables.push_back({"production", {}, false});
    for (const model::Target& target : model_.targets) {
      const int value = static_cast<int>(domain_.state_variables[0].values.size());
      domain_.state_variables[0].values.push_back(GroupValue(target.id));
      target_value_[target.id] = {0, value};
      domain_.goals.push_back({0, value});
      const int variable = static_cast<int>(domain_.state_variables.size());
      out_.target_variables.push_back(variable);
      timeline::StateVariable target_variable{target.id, {}, false};
      timeline::RuleAlternative all_tasks;
      for (const std::string& task : target.task_ids) {
        task_value_[task] = {variable, static_cast<int>(target_variable.values.size())};
        target_variable.values.push_back(GroupValue(task));
        if (auto least = least_nominal_.find(task); least != least_nominal_.end()) {
          target_variable.values.back().expected_duration = least->second;
        }
        all_tasks.requirements.push_back({task_value_[task], timeline::Relation::kDuring});
      }
      domain_.state_variables.push_back(std::move(target_variable));
      domain_.rules.push_back({{0, value}, {all_tasks}});
    }
  }

  // Worker behaviours: their values are the tasks they may do.
  void AddWorkers() {
    for (size_t w = 0; w < model_.workers.size(); ++w) {
      const model::Worker& worker = model_.workers[w];
      out_.worker_variables.push_back(static_cast<int>(domain_.state_variables.size()));
      out_.worker_ids.push_back(worker.id);
      out_.worker_controllability.push_back(options_.fixed_durations ? model::Controllability::kControllable
                                                                     : model::EffectiveControllability(worker));
      domain_.state_variables.push_back({worker.id, {}, true});
    }
  }

  // Each task is done by one of the workers that may do it, for its duration.
  void AddTaskAlternatives() {
    for (const model::Task& task : model_.tasks) {
      timeline::SynchronizationRule rule{task_value_.at(task.id), {}};
      for (const model::TaskDuration& duration : task.durations) {
        const size_t w = worker_index_.at(duration.worker_id);
        auto& variable = domain_.state_variables[out_.worker_variables[w]];
        timeline::Value value;
        value.name = task.id;
        value.expected_duration = duration.nominal_s;
        value.duration = options_.fixed_durations ? temporal::Interval{duration.nominal_s, duration.nominal_s}
                                                  : temporal::Interval{duration.min_s(), duration.max_s()};
        value.controllability = out_.worker_controllability[w];
        worker_value_[w][task.id] = static_cast<int>(variable.values.size());
        rule.alternatives.push_back(
            {{{{out_.worker_variables[w], static_cast<int>(variable.values.size())}, timeline::Relation::kEquals}}});
        variable.values.push_back(value);
      }
      domain_.rules.push_back(std::move(rule));
    }
  }

  void AddReleases() {
    for (const model::Release& release : model_.releases) {
      for (size_t w = 0; w < model_.workers.size(); ++w) {
        auto value = worker_value_[w].find(release.task_id);
        if (value == worker_value_[w].end()) continue;
        domain_.state_variables[out_.worker_variables[w]].values[value->second].earliest_start =
            release.earliest_start_s;
      }
    }
  }

  // A running task comes first on its worker's timeline: before every other value of that worker.
  void PutRunningTasksFirst() {
    for (const model::RunningTask& running : model_.running) {
      const size_t w = worker_index_.at(running.worker_id);
      const int variable = out_.worker_variables[w];
      const int value = worker_value_[w].at(running.task_id);
      for (int other = 0; other < static_cast<int>(domain_.state_variables[variable].values.size()); ++other) {
        if (other != value) domain_.orderings.push_back({{variable, value}, {variable, other}, 0.0});
      }
    }
  }

  void AddPrecedences() {
    for (const model::Precedence& precedence : model_.precedences) {
      auto ref = [&](const std::string& id) {
        auto task = task_value_.find(id);
        return task != task_value_.end() ? task->second : target_value_.at(id);
      };
      domain_.orderings.push_back({ref(precedence.before), ref(precedence.after), precedence.min_gap_s});
    }
  }

  // Synergy: a blocking entry excludes the overlap of its two tasks, another one costs time.
  void AddSynergy() {
    std::set<std::string> running;
    for (const model::RunningTask& task : model_.running) running.insert(task.task_id);
    for (const model::SynergyEntry& entry : model_.synergy) {
      // Two tasks under way together already overlap: nothing is left to order.
      if (entry.blocking && running.count(entry.robot_task_id) && running.count(entry.human_task_id)) continue;
      for (size_t r = 0; r < model_.workers.size(); ++r) {
        if (model_.workers[r].kind != model::WorkerKind::kRobot) continue;
        auto robot_value = worker_value_[r].find(entry.robot_task_id);
        if (robot_value == worker_value_[r].end()) continue;
        for (size_t h = 0; h < model_.workers.size(); ++h) {
          if (model_.workers[h].kind != model::WorkerKind::kHuman) continue;
          auto human_value = worker_value_[h].find(entry.human_task_id);
          if (human_value == worker_value_[h].end()) continue;
          const timeline::ValueRef robot{out_.worker_variables[r], robot_value->second};
          const timeline::ValueRef human{out_.worker_variables[h], human_value->second};
          const bool robot_running = running.count(entry.robot_task_id) > 0;
          if (entry.blocking && (robot_running || running.count(entry.human_task_id))) {
            // A task under way cannot wait: it goes first.
            domain_.orderings.push_back(robot_running ? timeline::Ordering{robot, human, 0.0}
                                                      : timeline::Ordering{human, robot, 0.0});
          } else if (entry.blocking) {
            domain_.exclusions.push_back({robot, human});
          } else {
            domain_.overlap_costs.push_back({robot, human, entry.extra_s});
          }
        }
      }
    }
  }

  const model::ProcessModel& model_;
  const CompileOptions& options_;
  CompiledProcess out_;
  timeline::Domain& domain_ = out_.domain;
  std::map<std::string, ValueRef> target_value_;  // target id -> its value on the production variable
  std::map<std::string, ValueRef> task_value_;    // task id -> its value on its target's variable
  std::map<std::string, size_t> worker_index_;
  std::vector<std::map<std::string, int>> worker_value_;  // per worker: task id -> its value
  // A task's token on its target takes at least the least nominal duration of any worker that may do it:
  // what the expected schedule counts for it before its worker is chosen (a bound along precedences).
  std::map<std::string, double> least_nominal_;
};

}  // namespace

CompiledProcess CompileProcess(const model::ProcessModel& model, const CompileOptions& options) {
  return Compiler(model, options).Run();
}

model::ProcessPlan DecodePlan(const CompiledProcess& compiled, const timeline::PartialPlan& plan,
                              const timeline::Estimate& estimate) {
  const timeline::Domain& domain = compiled.domain;
  const auto& network = plan.network();
  const std::vector<double>& expected = plan.ExpectedTimes();
  model::ProcessPlan out;
  out.makespan_s = estimate.makespan;
  out.synergy_s = estimate.synergy;
  std::vector<std::string> worker_of_variable(domain.state_variables.size());
  for (size_t w = 0; w < compiled.worker_variables.size(); ++w) {
    worker_of_variable[compiled.worker_variables[w]] = compiled.worker_ids[w];
  }
  std::vector<model::PlannedTimeline> timelines(domain.state_variables.size());
  for (size_t sv = 0; sv < domain.state_variables.size(); ++sv) {
    timelines[sv].state_variable = domain.state_variables[sv].name;
    timelines[sv].worker_id = worker_of_variable[sv];
  }
  for (const timeline::Token& token : plan.tokens()) {
    const timeline::Value& value = domain.value(token.value);
    model::PlannedToken planned;
    planned.value = value.name;
    planned.start = {network.Earliest(token.start), network.Latest(token.start)};
    planned.end = {network.Earliest(token.end), network.Latest(token.end)};
    const temporal::Interval duration = network.Distance(token.start, token.end);
    planned.duration = {duration.lb, duration.ub};
    planned.controllability = value.controllability;
    planned.expected_start_s = expected[token.start];
    planned.expected_end_s = expected[token.end];
    timelines[token.value.state_variable].tokens.push_back(planned);
  }
  for (auto& timeline : timelines) {
    std::stable_sort(timeline.tokens.begin(), timeline.tokens.end(), [](const auto& a, const auto& b) {
      return a.expected_start_s < b.expected_start_s;
    });
  }
  out.timelines = std::move(timelines);
  return out;
}

}  // namespace tandem::process
