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

// One network as it is built: the plan's tokens on their workers, then the model's constraints over them.
class NetworkBuilder {
 public:
  NetworkBuilder(const model::ProcessModel& model, const model::ProcessPlan& plan, const PlanNetworkOptions& options)
      : model_(model), plan_(plan), options_(options) {
    for (const auto& worker : model.workers) workers_[worker.id] = &worker;
    for (const auto& task : model.tasks) tasks_[task.id] = &task;
    for (const model::RunningTask& task : model.running) running_.insert(task.task_id);
  }

  absl::StatusOr<PlanNetwork> Build() && {
    if (options_.held_schedule) {
      if (auto s = HoldSchedule(); !s.ok()) return s;
    }
    for (const auto& timeline : plan_.timelines) {
      if (auto s = AddTimeline(timeline); !s.ok()) return s;
    }
    for (auto step :
         {&NetworkBuilder::CheckEveryTaskDone, &NetworkBuilder::AddReleases, &NetworkBuilder::AddPrecedences,
          &NetworkBuilder::AddBlockingPairs, &NetworkBuilder::AddHorizon}) {
      if (auto s = (this->*step)(); !s.ok()) return s;
    }
    return std::move(out_);
  }

 private:
  // A held schedule's times: the plan's schedule at nominal durations, as early as possible.
  absl::Status HoldSchedule() {
    PlanNetworkOptions nominal;
    nominal.fixed_durations = true;
    nominal.tolerance = options_.tolerance;
    auto scheduled = BuildPlanNetwork(model_, plan_, nominal);
    if (!scheduled.ok()) return scheduled.status();
    for (const auto& [task, token] : scheduled->tasks) {
      held_[task] = {scheduled->network.Earliest(token.start), scheduled->network.Earliest(token.end)};
    }
    return absl::OkStatus();
  }

  absl::Status AddTimeline(const model::PlannedTimeline& timeline) {
    if (timeline.worker_id.empty()) return absl::OkStatus();
    auto worker = workers_.find(timeline.worker_id);
    if (worker == workers_.end()) return Violation(StrCat("timeline of unknown worker ", Quoted(timeline.worker_id)));
    const bool contingent = !options_.fixed_durations && !options_.held_schedule &&
                            model::EffectiveControllability(*worker->second) != model::Controllability::kControllable;
    std::vector<std::string>& sequence = out_.sequences[timeline.worker_id];
    for (const auto& token : timeline.tokens) {
      if (auto s = AddToken(timeline, token, contingent, sequence); !s.ok()) return s;
    }
    return absl::OkStatus();
  }

  // A token: its task on its worker, for the duration that worker takes, after the worker's previous one.
  absl::Status AddToken(const model::PlannedTimeline& timeline, const model::PlannedToken& token, bool contingent,
                        std::vector<std::string>& sequence) {
    auto task = tasks_.find(token.value);
    if (task == tasks_.end())
      return Violation(StrCat("worker ", Quoted(timeline.worker_id), " does unknown task ", Quoted(token.value)));
    const auto duration = std::find_if(task->second->durations.begin(), task->second->durations.end(),
                                       [&](const auto& d) { return d.worker_id == timeline.worker_id; });
    if (duration == task->second->durations.end()) {
      return Violation(
          StrCat("task ", Quoted(token.value), " is done by ", Quoted(timeline.worker_id), ", who may not do it"));
    }
    if (auto done = out_.tasks.find(token.value); done != out_.tasks.end()) {
      return Violation(StrCat("task ", Quoted(token.value), " is done twice (by ", Quoted(done->second.worker_id),
                              " and \"", timeline.worker_id, "\")"));
    }
    const auto start = network_.AddPoint(StrCat("start(", token.value, ")"));
    const auto end = network_.AddPoint(StrCat("end(", token.value, ")"));
    const double lb = options_.held_schedule ? 0.0 : options_.fixed_durations ? duration->nominal_s : duration->min_s();
    const double ub = options_.held_schedule || options_.fixed_durations ? duration->nominal_s : duration->max_s();
    absl::Status status =
        contingent ? network_.AddContingentLink(start, end, lb, ub) : network_.AddConstraint(start, end, lb, ub);
    const double release = running_.count(token.value) ? 0.0 : options_.release_s;
    if (status.ok()) status = network_.AddConstraint(kOrigin, start, release, kInfinity);
    if (status.ok() && options_.held_schedule) {
      const model::TimeInterval& times = held_.at(token.value);
      status = network_.AddConstraint(kOrigin, start, times.lower_s + release, kInfinity);
      if (status.ok()) status = network_.AddConstraint(kOrigin, end, 0.0, times.upper_s + release + options_.tolerance);
    }
    if (status.ok() && options_.plan_windows) {
      status = network_.AddConstraint(kOrigin, start, token.start.lower_s - options_.tolerance,
                                      token.start.upper_s + options_.tolerance);
    }
    // A timeline's tokens never overlap: each starts after the previous one ends.
    if (status.ok() && !sequence.empty())
      status = network_.AddConstraint(out_.tasks[sequence.back()].end, start, 0.0, kInfinity);
    if (!status.ok())
      return Violation(
          StrCat("timeline of ", Quoted(timeline.worker_id), " at task ", Quoted(token.value), ": ", status.message()));
    out_.tasks[token.value] = {start, end, timeline.worker_id, *duration, {lb, ub}, contingent};
    planned_start_[token.value] = {token.start.lower_s, token.expected_start_s};
    sequence.push_back(token.value);
    return absl::OkStatus();
  }

  absl::Status CheckEveryTaskDone() {
    for (const auto& task : model_.tasks) {
      if (!out_.tasks.count(task.id)) return Violation(StrCat("task ", Quoted(task.id), " is done by nobody"));
    }
    return absl::OkStatus();
  }

  absl::Status AddReleases() {
    for (const model::Release& release : model_.releases) {
      const absl::Status status =
          network_.AddConstraint(kOrigin, out_.tasks[release.task_id].start, release.earliest_start_s, kInfinity);
      if (!status.ok()) {
        return Violation(
            StrCat("release of ", Quoted(release.task_id), " at ", release.earliest_start_s, " s: ", status.message()));
      }
    }
    return absl::OkStatus();
  }

  absl::Status AddPrecedences() {
    for (const model::Precedence& precedence : model::TaskPrecedences(model_)) {
      const absl::Status status = network_.AddConstraint(
          out_.tasks[precedence.before].end, out_.tasks[precedence.after].start, precedence.min_gap_s, kInfinity);
      if (!status.ok()) {
        return Violation(StrCat("precedence ", Quoted(precedence.before), " before ", Quoted(precedence.after), ": ",
                                status.message()));
      }
      out_.predecessors[precedence.after].emplace_back(precedence.before, precedence.min_gap_s);
    }
    return absl::OkStatus();
  }

  // A blocking pair, robot's task and human's, never overlaps: the one under way, or else the one the plan
  // starts first (by its earliest start, then its expected one), ends before the other starts.
  absl::Status AddBlockingPairs() {
    for (const model::SynergyEntry& entry : model_.synergy) {
      if (!entry.blocking || (running_.count(entry.robot_task_id) && running_.count(entry.human_task_id))) continue;
      auto robot = out_.tasks.find(entry.robot_task_id);
      auto human = out_.tasks.find(entry.human_task_id);
      if (robot == out_.tasks.end() || human == out_.tasks.end()) continue;  // unknown ids: validation names them
      if (workers_.at(robot->second.worker_id)->kind != model::WorkerKind::kRobot ||
          workers_.at(human->second.worker_id)->kind != model::WorkerKind::kHuman) {
        continue;  // allocated otherwise: the pair's geometry does not arise
      }
      // A task under way goes first: it cannot wait.
      const bool robot_first =
          running_.count(robot->first) ||
          (!running_.count(human->first) && planned_start_[robot->first] <= planned_start_[human->first]);
      const auto& [before, after] = robot_first ? std::pair(robot, human) : std::pair(human, robot);
      const absl::Status status = network_.AddConstraint(before->second.end, after->second.start, 0.0, kInfinity);
      if (!status.ok()) {
        return Violation(
            StrCat("blocking pair ", Quoted(before->first), " before ", Quoted(after->first), ": ", status.message()));
      }
      out_.predecessors[after->first].emplace_back(before->first, 0.0);
    }
    return absl::OkStatus();
  }

  absl::Status AddHorizon() {
    if (model_.max_process_time_s > 0.0) {
      for (const auto& [task, token] : out_.tasks) {
        if (auto s = network_.AddConstraint(kOrigin, token.end, 0.0, model_.max_process_time_s + options_.tolerance);
            !s.ok()) {
          return Violation(StrCat("task ", Quoted(task), " cannot end within max_process_time_s ",
                                  model_.max_process_time_s, ": ", s.message()));
        }
      }
    }
    return absl::OkStatus();
  }

  const model::ProcessModel& model_;
  const model::ProcessPlan& plan_;
  const PlanNetworkOptions& options_;
  std::map<std::string, const model::Worker*> workers_;
  std::map<std::string, const model::Task*> tasks_;
  std::set<std::string> running_;
  std::map<std::string, model::TimeInterval> held_;
  PlanNetwork out_;
  temporal::TemporalNetwork& network_ = out_.network;
  // Task id -> its earliest start in the plan, then its start in the plan's expected schedule.
  std::map<std::string, std::pair<double, double>> planned_start_;
};

}  // namespace

absl::StatusOr<PlanNetwork> BuildPlanNetwork(const model::ProcessModel& model, const model::ProcessPlan& plan,
                                             const PlanNetworkOptions& options) {
  return NetworkBuilder(model, plan, options).Build();
}

}  // namespace tandem::process
