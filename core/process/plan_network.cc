#include "core/process/plan_network.h"

#include <algorithm>
#include <set>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::process {
namespace {

using temporal::kInfinity;
using temporal::kOrigin;

absl::Status Violation(const std::string& what) { return absl::FailedPreconditionError(what); }

}  // namespace

absl::StatusOr<PlanNetwork> BuildPlanNetwork(const model::ProcessModel& model, const model::ProcessPlan& plan,
                                             const PlanNetworkOptions& options) {
  std::map<std::string, const model::Worker*> workers;
  for (const auto& worker : model.workers) workers[worker.id] = &worker;
  std::map<std::string, const model::Task*> tasks;
  for (const auto& task : model.tasks) tasks[task.id] = &task;

  // A held schedule's times: the plan's schedule at nominal durations, as early as possible.
  std::map<std::string, model::TimeInterval> held;
  if (options.held_schedule) {
    PlanNetworkOptions nominal;
    nominal.fixed_durations = true;
    nominal.tolerance = options.tolerance;
    auto scheduled = BuildPlanNetwork(model, plan, nominal);
    if (!scheduled.ok()) return scheduled.status();
    for (const auto& [task, token] : scheduled->tasks) {
      held[task] = {scheduled->network.Earliest(token.start), scheduled->network.Earliest(token.end)};
    }
  }
  std::set<std::string> running;
  for (const model::RunningTask& task : model.running) running.insert(task.task_id);

  PlanNetwork out;
  temporal::TemporalNetwork& network = out.network;
  // Task id -> its earliest start in the plan, then its start in the plan's expected schedule.
  std::map<std::string, std::pair<double, double>> planned_start;
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id.empty()) continue;
    auto worker = workers.find(timeline.worker_id);
    if (worker == workers.end()) return Violation(StrCat("timeline of unknown worker ", Quoted(timeline.worker_id)));
    const bool contingent = !options.fixed_durations && !options.held_schedule &&
                            model::EffectiveControllability(*worker->second) != model::Controllability::kControllable;
    std::vector<std::string>& sequence = out.sequences[timeline.worker_id];
    for (const auto& token : timeline.tokens) {
      auto task = tasks.find(token.value);
      if (task == tasks.end()) return Violation(StrCat("worker ", Quoted(timeline.worker_id), " does unknown task ", Quoted(token.value)));
      const auto duration = std::find_if(task->second->durations.begin(), task->second->durations.end(),
                                         [&](const auto& d) { return d.worker_id == timeline.worker_id; });
      if (duration == task->second->durations.end()) {
        return Violation(StrCat("task ", Quoted(token.value), " is done by ", Quoted(timeline.worker_id), ", who may not do it"));
      }
      if (auto done = out.tasks.find(token.value); done != out.tasks.end()) {
        return Violation(StrCat("task ", Quoted(token.value), " is done twice (by ", Quoted(done->second.worker_id), " and \"",
                                timeline.worker_id, "\")"));
      }
      const auto start = network.AddPoint(StrCat("start(", token.value, ")"));
      const auto end = network.AddPoint(StrCat("end(", token.value, ")"));
      const double lb = options.held_schedule ? 0.0 : options.fixed_durations ? duration->nominal_s : duration->min_s();
      const double ub = options.held_schedule || options.fixed_durations ? duration->nominal_s : duration->max_s();
      absl::Status status = contingent ? network.AddContingentLink(start, end, lb, ub) : network.AddConstraint(start, end, lb, ub);
      const double release = running.count(token.value) ? 0.0 : options.release_s;
      if (status.ok()) status = network.AddConstraint(kOrigin, start, release, kInfinity);
      if (status.ok() && options.held_schedule) {
        const model::TimeInterval& times = held.at(token.value);
        status = network.AddConstraint(kOrigin, start, times.lower_s + release, kInfinity);
        if (status.ok()) status = network.AddConstraint(kOrigin, end, 0.0, times.upper_s + release + options.tolerance);
      }
      if (status.ok() && options.plan_windows) {
        status = network.AddConstraint(kOrigin, start, token.start.lower_s - options.tolerance,
                                       token.start.upper_s + options.tolerance);
      }
      // A timeline's tokens never overlap: each starts after the previous one ends.
      if (status.ok() && !sequence.empty()) status = network.AddConstraint(out.tasks[sequence.back()].end, start, 0.0, kInfinity);
      if (!status.ok()) return Violation(StrCat("timeline of ", Quoted(timeline.worker_id), " at task ", Quoted(token.value), ": ", status.message()));
      out.tasks[token.value] = {start, end, timeline.worker_id, *duration, {lb, ub}, contingent};
      planned_start[token.value] = {token.start.lower_s, token.expected_start_s};
      sequence.push_back(token.value);
    }
  }
  for (const auto& task : model.tasks) {
    if (!out.tasks.count(task.id)) return Violation(StrCat("task ", Quoted(task.id), " is done by nobody"));
  }
  for (const model::Release& release : model.releases) {
    const absl::Status status = network.AddConstraint(kOrigin, out.tasks[release.task_id].start,
                                                      release.earliest_start_s, kInfinity);
    if (!status.ok()) {
      return Violation(StrCat("release of ", Quoted(release.task_id), " at ", release.earliest_start_s, " s: ", status.message()));
    }
  }
  for (const model::Precedence& precedence : model::TaskPrecedences(model)) {
    const absl::Status status = network.AddConstraint(out.tasks[precedence.before].end, out.tasks[precedence.after].start,
                                                      precedence.min_gap_s, kInfinity);
    if (!status.ok()) {
      return Violation(StrCat("precedence ", Quoted(precedence.before), " before ", Quoted(precedence.after), ": ", status.message()));
    }
    out.predecessors[precedence.after].emplace_back(precedence.before, precedence.min_gap_s);
  }
  // A blocking pair, robot's task and human's, never overlaps: the one under way, or else the one the plan
  // starts first (by its earliest start, then its expected one), ends before the other starts.
  for (const model::SynergyEntry& entry : model.synergy) {
    if (!entry.blocking || (running.count(entry.robot_task_id) && running.count(entry.human_task_id))) continue;
    auto robot = out.tasks.find(entry.robot_task_id);
    auto human = out.tasks.find(entry.human_task_id);
    if (robot == out.tasks.end() || human == out.tasks.end()) continue;  // unknown ids: validation names them
    if (workers.at(robot->second.worker_id)->kind != model::WorkerKind::kRobot ||
        workers.at(human->second.worker_id)->kind != model::WorkerKind::kHuman) {
      continue;  // allocated otherwise: the pair's geometry does not arise
    }
    // A task under way goes first: it cannot wait.
    const bool robot_first =
        running.count(robot->first) ||
        (!running.count(human->first) && planned_start[robot->first] <= planned_start[human->first]);
    const auto& [before, after] = robot_first ? std::pair(robot, human) : std::pair(human, robot);
    const absl::Status status = network.AddConstraint(before->second.end, after->second.start, 0.0, kInfinity);
    if (!status.ok()) {
      return Violation(
          StrCat("blocking pair ", Quoted(before->first), " before ", Quoted(after->first), ": ", status.message()));
    }
    out.predecessors[after->first].emplace_back(before->first, 0.0);
  }
  if (model.max_process_time_s > 0.0) {
    for (const auto& [task, token] : out.tasks) {
      if (auto s = network.AddConstraint(kOrigin, token.end, 0.0, model.max_process_time_s + options.tolerance); !s.ok()) {
        return Violation(StrCat("task ", Quoted(task), " cannot end within max_process_time_s ", model.max_process_time_s,
                                ": ", s.message()));
      }
    }
  }
  return out;
}

}  // namespace tandem::process
