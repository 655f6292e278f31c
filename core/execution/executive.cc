#include "core/execution/executive.h"

#include "core/common/enum_names.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "core/common/quote.h"
#include "core/common/stopwatch.h"
#include "core/common/str_cat.h"
#include "core/model/process_validation.h"
#include "core/temporal/controllability.h"

namespace tandem::execution {
namespace {

using temporal::kInfinity;
using temporal::kOrigin;

// A task under way past its longest duration may need up to its nominal duration again: half of it
// expected, give or take as much.
constexpr double kOverrunRemainingFraction = 0.5;

model::TimeInterval Window(const temporal::TemporalNetwork& network, temporal::TimePoint point, double origin_s) {
  return {origin_s + network.Earliest(point), origin_s + network.Latest(point)};
}

// What is left of a task that started `elapsed_s` ago: the durations it may still take.
model::TaskDuration Remaining(const model::TaskDuration& duration, double elapsed_s) {
  const double lowest = std::max(0.0, duration.min_s() - elapsed_s);
  const double highest = duration.max_s() - elapsed_s;
  if (highest <= lowest || highest <= 0.0) {
    const double nominal = kOverrunRemainingFraction * duration.nominal_s;
    return {duration.worker_id, nominal, nominal};
  }
  return {duration.worker_id, 0.5 * (lowest + highest), 0.5 * (highest - lowest)};
}

}  // namespace

std::string_view ToString(WorkerEventKind kind) {
  static constexpr std::array<std::string_view, 4> kNames = {"STARTED", "FINISHED", "FAILED", "REFUSED"};
  return EnumName(kind, kNames);
}

std::string_view ToString(ExecutionState state) {
  static constexpr std::array<std::string_view, 4> kNames = {"RUNNING", "SUCCEEDED", "FAILED", "CANCELLED"};
  return EnumName(state, kNames);
}

std::string_view ToString(ExecutionEventKind kind) {
  static constexpr std::array<std::string_view, 15> kNames = {"dispatched", "started",   "finished",     "failed",
                                                              "refused",    "overrun",   "action retry", "reallocated",
                                                              "replanned",  "succeeded", "aborted",      "cancelled",
                                                              "reopened",   "withdrawn", "resumed"};
  return EnumName(kind, kNames);
}

std::string_view ToString(PlanningLatency::Charge charge) {
  static constexpr std::array<std::string_view, 3> kNames = {"none", "measured", "fixed"};
  return EnumName(charge, kNames);
}

absl::Status ValidatePlanningLatency(const PlanningLatency& latency) {
  for (const auto& [name, value] : {std::pair{"replan_s", latency.replan_s}, std::pair{"action_s", latency.action_s}}) {
    if (!(value >= 0.0 && value <= kMaxPlanningLatency_s)) {
      return absl::InvalidArgumentError(
          StrCat("planning_latency.", name, ": ", value, " is not a time in [0, ", kMaxPlanningLatency_s, "] s"));
    }
  }
  return absl::OkStatus();
}

std::string_view ToString(TaskStatus status) {
  static constexpr std::array<std::string_view, 4> kNames = {"pending", "dispatched", "running", "done"};
  return EnumName(status, kNames);
}

Executive::Executive(model::ProcessModel model, const Clock& clock, RobotActionPlanner& robot_planner,
                     ExecutiveOptions options)
    : model_(std::move(model)), clock_(clock), robot_planner_(robot_planner), options_(std::move(options)) {
  for (const model::Worker& worker : model_.workers) workers_[worker.id] = &worker;
  for (const model::Task& task : model_.tasks) {
    tasks_[task.id] = &task;
    records_[task.id];
  }
  task_precedences_ = model::TaskPrecedences(model_);
}

absl::StatusOr<std::unique_ptr<Executive>> Executive::Start(model::ProcessModel model, model::ProcessPlan plan,
                                                             const Clock& clock, RobotActionPlanner& robot_planner,
                                                             ExecutiveOptions options) {
  if (auto status = model::ValidateProcessModel(model); !status.ok()) return status;
  if (auto status = model::ValidateProcessPlan(plan); !status.ok()) return status;
  if (auto status = ValidatePlanningLatency(options.latency); !status.ok()) return status;
  if (!model.running.empty()) {
    return absl::InvalidArgumentError("model.running: an execution starts with no task under way");
  }
  std::unique_ptr<Executive> executive(new Executive(std::move(model), clock, robot_planner, std::move(options)));
  executive->start_s_ = clock.NowS();
  executive->initial_plan_ = plan;
  if (auto status = executive->Adopt(executive->model_, std::move(plan), executive->start_s_); !status.ok()) return status;
  if (executive->options_.resumed) {
    executive->Log(executive->start_s_, ExecutionEventKind::kResumed, {}, {}, *executive->options_.resumed);
  }
  return executive;
}

absl::Status Executive::Adopt(const model::ProcessModel& planned_model, model::ProcessPlan plan, double origin_s,
                             double release_s) {
  // A FIXED_DURATION plan is held to its schedule (nominal durations, no flexibility): a late end is a
  // contingency, as the baseline prescribes.
  process::PlanNetworkOptions view;
  view.held_schedule = options_.replanning.fixed_durations;
  view.release_s = release_s;
  auto network = process::BuildPlanNetwork(planned_model, plan, view);
  if (!network.ok()) return absl::FailedPreconditionError(StrCat("plan: ", network.status().message()));
  // Only a plan whose promises a dispatcher can keep is dispatched.
  if (auto status = temporal::CheckDynamicControllability(network->network); !status.ok()) {
    return absl::FailedPreconditionError(StrCat("plan: ", status.message()));
  }
  // Tasks already under way started before this plan's origin: their remaining durations start at it. A
  // plan that refuses one is not adopted: the plan being dispatched stays whole.
  for (const model::RunningTask& running : planned_model.running) {
    if (records_[running.task_id].status != TaskStatus::kRunning) continue;
    if (!ObserveAt(network->network, network->tasks.at(running.task_id).start, 0.0)) {
      return absl::InternalError(StrCat("replanned network refused the start of running task ", running.task_id));
    }
  }
  for (const auto& [task, planned] : network->tasks) records_[task].worker_id = planned.worker_id;
  network_ = *std::move(network);
  plan_ = std::move(plan);
  origin_s_ = origin_s;
  return absl::OkStatus();
}

bool Executive::ObserveAt(temporal::TemporalNetwork& network, temporal::TimePoint point, double t) const {
  const temporal::Interval window = network.Distance(kOrigin, point);
  // Within the tolerance of the window, the observation is taken at the window's edge.
  const double clamped = std::clamp(t, std::min(window.lb, t + options_.tolerance_s), std::max(window.ub, t - options_.tolerance_s));
  return network.AddConstraint(kOrigin, point, clamped, clamped).ok();
}

bool Executive::Observe(temporal::TimePoint point, double time_s) {
  return ObserveAt(network_.network, point, time_s - origin_s_);
}

double Executive::LatestEnd(const process::PlannedTask& task) const {
  // A running task's start is observed (after a replan, at the new plan's origin, with what was left of
  // its duration), so its earliest start is when it started.
  if (task.contingent) return origin_s_ + network_.network.Earliest(task.start) + task.bounds.upper_s;
  return origin_s_ + network_.network.Latest(task.end);
}

double Executive::Latency(double measured_s, double fixed_s) const {
  switch (options_.latency.charge) {
    case PlanningLatency::Charge::kNone:
      return 0.0;
    case PlanningLatency::Charge::kMeasured:
      return measured_s;
    case PlanningLatency::Charge::kFixed:
      return fixed_s;
  }
  return 0.0;
}

bool Executive::IsRobot(const std::string& worker) const {
  auto it = workers_.find(worker);
  return it != workers_.end() && it->second->kind == model::WorkerKind::kRobot;
}

void Executive::Log(double time_s, ExecutionEventKind kind, const std::string& task, const std::string& worker,
                    std::string detail) {
  // The history is in the order things were taken. A report stamped a little before the latest event (its
  // worker's clock behind the server's, within worker_clock_skew_s) is logged at that event's time, so that
  // the history's times never go back; the task keeps the time its worker gave.
  if (!history_.empty()) time_s = std::max(time_s, history_.back().time_s);
  history_.push_back({time_s, kind, task, worker, std::move(detail)});
}

void Executive::Fail(double now_s, const std::string& why) {
  state_ = ExecutionState::kFailed;
  failure_ = why;
  Log(now_s, ExecutionEventKind::kAborted, {}, {}, why);
}

void Executive::Cancel(const std::string& reason) {
  if (state_ != ExecutionState::kRunning) return;
  state_ = ExecutionState::kCancelled;
  failure_ = reason;
  Log(clock_.NowS(), ExecutionEventKind::kCancelled, {}, {}, reason);
}

bool Executive::IsDue(const std::string& task, double now_s) const {
  const TaskRecord& record = records_.at(task);
  if (record.status != TaskStatus::kPending || record.retry_at_s > now_s || !PredecessorsDone(task)) return false;
  const double opens = origin_s_ + network_.network.Earliest(network_.tasks.at(task).start);
  return now_s + options_.tolerance_s >= opens;
}

bool Executive::PredecessorsDone(const std::string& task) const {
  const TaskRecord& record = records_.at(task);
  // The tasks before it on its worker's timeline have ended.
  for (const std::string& other : network_.sequences.find(record.worker_id)->second) {
    if (other == task) break;
    if (records_.at(other).status != TaskStatus::kDone) return false;
  }
  if (auto predecessors = network_.predecessors.find(task); predecessors != network_.predecessors.end()) {
    for (const auto& [before, gap] : predecessors->second) {
      if (records_.at(before).status != TaskStatus::kDone) return false;
    }
  }
  return true;
}

std::optional<Dispatch> Executive::DispatchTask(const std::string& task, double now_s) {
  TaskRecord& record = records_[task];
  const process::PlannedTask& planned = network_.tasks.at(task);
  Dispatch dispatch{task, record.worker_id, Window(network_.network, planned.start, origin_s_),
                    Window(network_.network, planned.end, origin_s_), std::nullopt};
  if (IsRobot(record.worker_id)) {
    RobotActionRequest request{task, record.worker_id, {}};
    for (const auto& [other, other_record] : records_) {
      const bool under_way = other_record.status == TaskStatus::kDispatched || other_record.status == TaskStatus::kRunning;
      if (under_way && !IsRobot(other_record.worker_id)) request.concurrent_human_tasks.push_back(other);
    }
    const auto planning_started = std::chrono::steady_clock::now();
    absl::StatusOr<action::ActionPlan> planned_action = robot_planner_.Plan(request);
    const double latency = Latency(SecondsSince(planning_started), options_.latency.action_s);
    action_latency_s_ += latency;
    if (!planned_action.ok()) {
      const bool beside_human = !request.concurrent_human_tasks.empty();
      int& attempts = beside_human ? record.failed_attempts_beside_human : record.failed_attempts;
      const int allowed = beside_human ? options_.robot_action_attempts_beside_human : options_.robot_action_attempts;
      ++attempts;
      const std::string why = StrCat("its action cannot be planned: ", planned_action.status().message());
      if (attempts < allowed) {
        record.retry_at_s = now_s + latency + options_.retry_wait_s;
        Log(now_s, ExecutionEventKind::kActionRetry, task, record.worker_id,
            StrCat(why, " (attempt ", attempts, " of ", allowed, beside_human ? " beside a human task" : "", ")"));
        if (beside_human) {
          // The human's reach may be what blocks it: it waits for the human tasks under way, and the rest
          // is replanned so that the robot does meanwhile what else the plan allows.
          std::set<std::string>& waits = waits_for_[task];
          const size_t before = waits.size();
          waits.insert(request.concurrent_human_tasks.begin(), request.concurrent_human_tasks.end());
          if (waits.size() != before) Replan(now_s, StrCat(task, " waits for the human tasks under way"));
        }
      } else {
        record.failed_attempts = record.failed_attempts_beside_human = 0;
        Reallocate(task, now_s, why);
      }
      return std::nullopt;
    }
    record.failed_attempts = record.failed_attempts_beside_human = 0;
    waits_for_.erase(task);
    // The robot starts once its action is planned.
    dispatch.start_window.lower_s = std::max(dispatch.start_window.lower_s, now_s + latency);
    record.distance_rad = planned_action->cost_rad;
    record.action_object_id = planned_action->object_id;
    dispatch.action = *std::move(planned_action);
  }
  record.status = TaskStatus::kDispatched;
  record.dispatched_s = now_s;
  record.duration_bounds = planned.bounds;
  Log(now_s, ExecutionEventKind::kDispatched, task, record.worker_id,
      StrCat("start in [", dispatch.start_window.lower_s, ", ", dispatch.start_window.upper_s, "] s"));
  return dispatch;
}

std::vector<Dispatch> Executive::Step() {
  std::vector<Dispatch> dispatches;
  const double now = clock_.NowS();
  if (state_ != ExecutionState::kRunning) return dispatches;
  // Overruns and late starts: the plan no longer holds.
  std::vector<std::string> unstarted;  // dispatched past the dispatch timeout
  for (const auto& [task, record] : records_) {
    auto in_plan = network_.tasks.find(task);  // done tasks are not in a replanned network
    if (in_plan == network_.tasks.end() || record.status == TaskStatus::kDone) continue;
    const process::PlannedTask& planned = in_plan->second;
    if (record.status == TaskStatus::kRunning && now > LatestEnd(planned) + options_.tolerance_s) {
      Log(now, ExecutionEventKind::kOverrun, task, record.worker_id,
          StrCat("still running ", now - *record.start_s, " s after its start, past ",
                 planned.contingent ? "its longest duration" : "its planned end"));
      Replan(now, StrCat(task, " ran past its longest duration"));
      break;
    }
    if (record.status == TaskStatus::kDispatched &&
        now > origin_s_ + network_.network.Latest(planned.start) + options_.tolerance_s) {
      Log(now, ExecutionEventKind::kOverrun, task, record.worker_id, "not started when its start window closed");
      Replan(now, StrCat(task, " did not start within its window"));
      break;
    }
    // A worker that never starts what it was sent (its screen off, its driver hung) would hold the task
    // for good: past the dispatch timeout the task is taken back, as a refusal, and given to whom the
    // model allows (back to this worker, later, if it is the only one).
    if (record.status == TaskStatus::kDispatched && options_.dispatch_timeout_s > 0.0 &&
        now > record.dispatched_s + options_.dispatch_timeout_s + options_.tolerance_s) {
      unstarted.push_back(task);
    }
  }
  // Every one of them, not one per report: two silent workers both lose their tasks now.
  for (const std::string& task : unstarted) {
    const TaskRecord& record = records_.at(task);
    // A take-back's replan before may have ended the execution or moved this task on.
    if (state_ != ExecutionState::kRunning || record.status != TaskStatus::kDispatched) continue;
    const std::string worker = record.worker_id;
    const std::string why = StrCat("not started within ", options_.dispatch_timeout_s, " s of its dispatch");
    Log(now, ExecutionEventKind::kRefused, task, worker, why);
    TakeBack(task, now, StrCat(why, " by ", worker));
  }
  // Dispatch until nothing more is due (a replan after a failed action may make other tasks due).
  for (bool progress = true; progress && state_ == ExecutionState::kRunning;) {
    progress = false;
    for (const auto& [worker, sequence] : network_.sequences) {
      for (const std::string& task : sequence) {
        if (state_ != ExecutionState::kRunning) break;
        if (!IsDue(task, now)) continue;
        const size_t replans_before = replans_.size();
        if (auto dispatch = DispatchTask(task, now)) {
          dispatches.push_back(*std::move(dispatch));
          progress = true;
        }
        // A replan replaced the sequences being walked: start over on the new ones.
        if (replans_.size() != replans_before) {
          progress = true;
          break;
        }
      }
      if (progress) break;
    }
  }
  return dispatches;
}

absl::StatusOr<WorkerEvent> Executive::Checked(const WorkerEvent& reported, double now) const {
  WorkerEvent event = reported;
  if (state_ != ExecutionState::kRunning) {
    return absl::FailedPreconditionError(StrCat("the execution is ", ToString(state_), ": no more events"));
  }
  if (!workers_.count(event.worker_id)) {
    return absl::InvalidArgumentError(StrCat("worker_id: ", Quoted(event.worker_id), " is not a worker of the model"));
  }
  auto found = records_.find(event.task_id);
  if (found == records_.end()) {
    return absl::InvalidArgumentError(StrCat("task_id: ", Quoted(event.task_id), " is not a task of the model"));
  }
  const TaskRecord& record = found->second;
  const std::string what = StrCat(ToString(event.kind), " of task ", event.task_id, " from worker ", event.worker_id);
  if (!std::isfinite(event.time_s) || event.time_s > now + options_.tolerance_s + options_.worker_clock_skew_s) {
    return absl::InvalidArgumentError(StrCat("time_s: ", event.time_s, " for ", what, " is not a time up to now (", now, " s)"));
  }
  event.time_s = std::min(event.time_s, now);  // a worker's clock a little ahead of ours
  const bool dispatched_here = record.worker_id == event.worker_id && record.status != TaskStatus::kPending &&
                               record.status != TaskStatus::kDone;
  if (!dispatched_here) {
    return absl::FailedPreconditionError(StrCat(what, ": the task is ", ToString(record.status),
                                                record.status == TaskStatus::kPending ? "" : StrCat(" on ", record.worker_id),
                                                ", not dispatched to this worker"));
  }
  const bool needs_running = event.kind == WorkerEventKind::kFinished || event.kind == WorkerEventKind::kFailed;
  if (needs_running != (record.status == TaskStatus::kRunning)) {
    return absl::FailedPreconditionError(StrCat(what, ": the task is ", ToString(record.status),
                                                needs_running ? " (not started yet)" : " (already started)"));
  }
  const double earliest = needs_running ? *record.start_s : record.dispatched_s;
  if (event.time_s < earliest - options_.tolerance_s - options_.worker_clock_skew_s) {
    return absl::InvalidArgumentError(StrCat("time_s: ", event.time_s, " for ", what, " is before the task was ",
                                             needs_running ? "started" : "dispatched", " (", earliest, " s)"));
  }
  event.time_s = std::max(event.time_s, earliest);  // a worker's clock a little behind ours
  if (event.kind == WorkerEventKind::kFinished && (!std::isfinite(event.safety_hold_s) || event.safety_hold_s < 0.0 ||
                                                   event.safety_hold_s > event.time_s - *record.start_s + options_.tolerance_s)) {
    return absl::InvalidArgumentError(StrCat("safety_hold_s: ", event.safety_hold_s, " for ", what,
                                             " must be in [0, the task's duration]"));
  }
  if (event.reason.size() > kMaxWorkerReasonBytes) {
    return absl::InvalidArgumentError(StrCat("message: ", event.reason.size(), " bytes for ", what, "; at most ",
                                             kMaxWorkerReasonBytes));
  }
  // Shown on operators' screens and in logs: one line, no control characters.
  event.reason = Escaped(event.reason, kMaxWorkerReasonBytes, /*quotes=*/false);
  if (event.kind == WorkerEventKind::kFinished && options_.check_used_object) {
    TaskProgress done = ProgressOf(event.task_id);
    done.status = TaskStatus::kDone;
    done.actual_end_s = event.time_s;
    done.object_id = event.object_id.empty() ? record.action_object_id : event.object_id;
    if (auto s = options_.check_used_object(done); !s.ok()) {
      return absl::Status(s.code(), StrCat(what, ": ", s.message()));
    }
  }
  return event;
}

absl::Status Executive::Check(const WorkerEvent& event, double at_s) const { return Checked(event, at_s).status(); }

absl::Status Executive::Report(const WorkerEvent& reported) {
  const double now = clock_.NowS();
  auto checked = Checked(reported, now);
  if (!checked.ok()) return checked.status();
  const WorkerEvent& event = *checked;
  TaskRecord& record = records_.at(event.task_id);
  const process::PlannedTask& planned = network_.tasks.at(event.task_id);
  switch (event.kind) {
    case WorkerEventKind::kStarted: {
      record.status = TaskStatus::kRunning;
      record.start_s = event.time_s;
      Log(event.time_s, ExecutionEventKind::kStarted, event.task_id, event.worker_id);
      if (!Observe(planned.start, event.time_s)) {
        Log(now, ExecutionEventKind::kOverrun, event.task_id, event.worker_id, "started outside its window");
        Replan(now, StrCat(event.task_id, " started outside its window"));
      }
      break;
    }
    case WorkerEventKind::kFinished: {
      const TaskRecord before = record;
      record.status = TaskStatus::kDone;
      record.end_s = event.time_s;
      record.object_id = event.object_id.empty() ? record.action_object_id : event.object_id;
      record.safety_hold_s = event.safety_hold_s;
      if (options_.on_task_done) {
        // The task is done only once its effect is recorded: a failed record leaves it running.
        auto recorded = options_.on_task_done(ProgressOf(event.task_id));
        if (!recorded.ok()) {
          record = before;
          return recorded.status();
        }
        record.object_id = *std::move(recorded);
      }
      Log(event.time_s, ExecutionEventKind::kFinished, event.task_id, event.worker_id, record.object_id);
      const bool all_done = std::all_of(records_.begin(), records_.end(),
                                        [](const auto& entry) { return entry.second.status == TaskStatus::kDone; });
      if (all_done) {
        state_ = ExecutionState::kSucceeded;
        Log(now, ExecutionEventKind::kSucceeded, {}, {});
      } else if (!Observe(planned.end, event.time_s)) {
        Log(now, ExecutionEventKind::kOverrun, event.task_id, event.worker_id, "ended outside its window");
        Replan(now, StrCat(event.task_id, " ended outside its window"));
      }
      break;
    }
    case WorkerEventKind::kFailed:
    case WorkerEventKind::kRefused: {
      const bool refused = event.kind == WorkerEventKind::kRefused;
      Log(event.time_s, refused ? ExecutionEventKind::kRefused : ExecutionEventKind::kFailed, event.task_id,
          event.worker_id, event.reason);
      TakeBack(event.task_id, now, StrCat(refused ? "refused" : "failed", " by ", event.worker_id,
                                          event.reason.empty() ? "" : StrCat(" (", event.reason, ")")));
      break;
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<Executive::TaskRecord*> Executive::RecordToRedo(const std::string& task_id, std::string_view what) {
  if (state_ != ExecutionState::kRunning) {
    return absl::FailedPreconditionError(StrCat("the execution is ", ToString(state_), ": nothing to ", what));
  }
  auto found = records_.find(task_id);
  if (found == records_.end()) return absl::InvalidArgumentError(StrCat("task_id: ", Quoted(task_id), " is not a task of the model"));
  return &found->second;
}

void Executive::Redo(const std::string& task_id, ExecutionEventKind kind, const std::string& why, std::string_view done_as) {
  const double now = clock_.NowS();
  TaskRecord& record = records_.at(task_id);
  const std::string worker = record.worker_id;
  record = TaskRecord{};
  record.worker_id = worker;
  Log(now, kind, task_id, worker, why);
  Replan(now, StrCat(task_id, " ", done_as, ": ", why));
}

absl::Status Executive::Reopen(const std::string& task_id, const std::string& why) {
  absl::StatusOr<TaskRecord*> record = RecordToRedo(task_id, "reopen");
  if (!record.ok()) return record.status();
  if ((*record)->status != TaskStatus::kDone) {
    return absl::FailedPreconditionError(StrCat("task ", task_id, " is ", ToString((*record)->status), ", not done"));
  }
  Redo(task_id, ExecutionEventKind::kReopened, why, "reopened");
  return absl::OkStatus();
}

absl::Status Executive::Withdraw(const std::string& task_id, const std::string& why) {
  absl::StatusOr<TaskRecord*> record = RecordToRedo(task_id, "withdraw");
  if (!record.ok()) return record.status();
  if ((*record)->status != TaskStatus::kDispatched && (*record)->status != TaskStatus::kRunning) {
    return absl::FailedPreconditionError(
        StrCat("task ", task_id, " is ", ToString((*record)->status), ", not dispatched or running"));
  }
  Redo(task_id, ExecutionEventKind::kWithdrawn, why, "withdrawn");
  return absl::OkStatus();
}

void Executive::TakeBack(const std::string& task, double now_s, const std::string& why) {
  TaskRecord& record = records_.at(task);
  record.status = TaskStatus::kPending;
  record.start_s.reset();
  record.distance_rad = 0.0;
  Reallocate(task, now_s, why);
}

void Executive::Reallocate(const std::string& task, double now_s, const std::string& why) {
  const std::string worker = records_[task].worker_id;
  excluded_workers_[task].insert(worker);
  const model::Task& model_task = *tasks_.at(task);
  const bool another = std::any_of(model_task.durations.begin(), model_task.durations.end(), [&](const auto& d) {
    return !excluded_workers_[task].count(d.worker_id);
  });
  if (!another) {
    // Its only worker gets it back, later in a new plan: a refusal or a failed grasp is seldom for good.
    int& given_back = given_back_[task];
    if (given_back < options_.sole_worker_attempts - 1) {
      ++given_back;
      excluded_workers_[task].erase(worker);
      records_[task].retry_at_s = now_s + options_.retry_wait_s;  // not offered again at once
      Log(now_s, ExecutionEventKind::kReallocated, task, worker,
          StrCat(why, "; no other worker may do it: back to ", worker, " (", given_back, " of ",
                 options_.sole_worker_attempts - 1, ")"));
      Replan(now_s, StrCat(task, ": ", why));
      return;
    }
    Fail(now_s, StrCat("task ", task, ": ", why, "; no other worker may do it (given back to ", worker, " ", given_back,
                       " times)"));
    return;
  }
  Log(now_s, ExecutionEventKind::kReallocated, task, worker, why);
  Replan(now_s, StrCat(task, ": ", why));
}

absl::StatusOr<model::ProcessModel> Executive::RemainingModel(double now_s) const {
  model::ProcessModel remaining;
  remaining.name = model_.name;
  remaining.workers = model_.workers;
  if (model_.max_process_time_s > 0.0) {
    // The model's horizon counts from the execution's start, not from the clock's (which may have run
    // through an offline phase before it).
    remaining.max_process_time_s = model_.max_process_time_s - (now_s - start_s_);
    if (remaining.max_process_time_s <= 0.0) {
      return absl::FailedPreconditionError(StrCat("max_process_time_s ", model_.max_process_time_s, " has passed"));
    }
  }
  for (const model::Task& task : model_.tasks) {
    const TaskRecord& record = records_.at(task.id);
    if (record.status == TaskStatus::kDone) continue;
    model::Task left{task.id, {}};
    if (record.status == TaskStatus::kPending) {
      for (const model::TaskDuration& duration : task.durations) {
        if (!excluded_workers_.count(task.id) || !excluded_workers_.at(task.id).count(duration.worker_id)) {
          left.durations.push_back(duration);
        }
      }
    } else {
      // Dispatched or running: it stays with its worker, first, with what is left of its duration.
      const auto duration = std::find_if(task.durations.begin(), task.durations.end(),
                                         [&](const auto& d) { return d.worker_id == record.worker_id; });
      const double elapsed = record.start_s ? now_s - *record.start_s : 0.0;
      left.durations.push_back(Remaining(*duration, elapsed));
      remaining.running.push_back({task.id, record.worker_id});
    }
    remaining.tasks.push_back(std::move(left));
  }
  for (const model::Target& target : model_.targets) {
    model::Target left{target.id, {}};
    for (const std::string& task : target.task_ids) {
      if (records_.at(task).status != TaskStatus::kDone) left.task_ids.push_back(task);
    }
    if (!left.task_ids.empty()) remaining.targets.push_back(std::move(left));
  }
  // The model's precedences between the tasks still to start (a target's hold for each of its tasks). One
  // whose earlier side is done leaves what is left of its gap after that task's end: a release time, from
  // the remaining model's start (now).
  auto pending = [&](const std::string& task) { return records_.at(task).status == TaskStatus::kPending; };
  std::map<std::string, double> ended_at;
  for (const model::Precedence& precedence : task_precedences_) {
    const TaskRecord& before = records_.at(precedence.before);
    if (before.status == TaskStatus::kDone) {
      ended_at[precedence.before] = *before.end_s;
    } else if (pending(precedence.after)) {
      remaining.precedences.push_back(precedence);
    }
  }
  remaining.releases = model::ReleasesAfterDoneTasks(task_precedences_, ended_at, pending, now_s);
  // A robot task whose action was blocked beside human tasks starts after those still to end.
  for (const auto& [task, humans] : waits_for_) {
    if (records_.at(task).status != TaskStatus::kPending) continue;
    for (const std::string& human : humans) {
      if (records_.at(human).status != TaskStatus::kDone) remaining.precedences.push_back({human, task, 0.0});
    }
  }
  for (const model::SynergyEntry& entry : model_.synergy) {
    if (records_.at(entry.robot_task_id).status != TaskStatus::kDone &&
        records_.at(entry.human_task_id).status != TaskStatus::kDone) {
      remaining.synergy.push_back(entry);
    }
  }
  return remaining;
}

void Executive::Replan(double now_s, const std::string& why) {
  const auto planning_started = std::chrono::steady_clock::now();
  absl::StatusOr<model::ProcessModel> remaining = RemainingModel(now_s);
  if (!remaining.ok()) {
    Fail(now_s, StrCat("cannot replan after ", why, ": ", remaining.status().message()));
    return;
  }
  Termination termination = Termination::After(options_.replanning_budget_s);
  termination.max_iterations = options_.replanning_max_nodes;
  // Warm start: the search begins from the plan being replaced (its allocation and order); FEASIBLE then
  // keeps it as it is, re-timed. The FIXED_DURATION baseline replans from scratch, as its planner would.
  process::ProcessPlanningOptions planning = options_.replanning;
  if (!planning.fixed_durations) planning.warm_start = plan_;
  absl::StatusOr<process::ProcessPlanningResult> replanned = process::PlanProcess(*remaining, planning, termination);
  if (!replanned.ok()) {
    Fail(now_s, StrCat("cannot replan after ", why, ": ", replanned.status().message()));
    return;
  }
  const double latency = Latency(SecondsSince(planning_started), options_.latency.replan_s);
  if (auto status = Adopt(*remaining, std::move(replanned->plan), now_s, latency); !status.ok()) {
    Fail(now_s, StrCat("cannot replan after ", why, ": ", status.message()));
    return;
  }
  replans_.push_back({now_s, replanned->planning_time_s, latency, plan_.makespan_s, replanned->lower_bound_s});
  const double gap = replanned->lower_bound_s > 0.0
                         ? 100.0 * (plan_.makespan_s - replanned->lower_bound_s) / replanned->lower_bound_s
                         : 0.0;
  Log(now_s, ExecutionEventKind::kReplanned, {}, {},
      StrCat(why, "; ", remaining->tasks.size(), " tasks left, expected to end at ", now_s + latency + plan_.makespan_s,
             " s, within ", gap, " % of the lower bound (planned in ", replanned->planning_time_s * 1e3, " ms",
             latency > 0.0 ? StrCat(", ", latency, " s charged") : std::string(), ")"));
}

TaskProgress Executive::ProgressOf(const std::string& task) const {
  const TaskRecord& record = records_.at(task);
  const bool in_flight = record.status == TaskStatus::kDispatched || record.status == TaskStatus::kRunning;
  TaskProgress progress{task, record.worker_id, record.status, {}, {}, record.start_s, record.end_s,
                        in_flight && record.object_id.empty() ? record.action_object_id : record.object_id};
  if (auto planned = network_.tasks.find(task); planned != network_.tasks.end()) {
    progress.start_window = Window(network_.network, planned->second.start, origin_s_);
    progress.end_window = Window(network_.network, planned->second.end, origin_s_);
  }
  if (record.start_s) progress.start_window = {*record.start_s, *record.start_s};
  if (record.end_s) progress.end_window = {*record.end_s, *record.end_s};
  return progress;
}

std::vector<TaskProgress> Executive::Progress() const {
  std::vector<TaskProgress> progress;
  for (const model::Task& task : model_.tasks) progress.push_back(ProgressOf(task.id));
  return progress;
}

ExecutionMetrics Executive::Metrics() const {
  ExecutionMetrics metrics;
  for (const auto& [task, record] : records_) {
    if (record.status != TaskStatus::kDone) continue;
    const double took = *record.end_s - *record.start_s;
    if (took < record.duration_bounds.lower_s - options_.tolerance_s ||
        took > record.duration_bounds.upper_s + options_.tolerance_s) {
      ++metrics.tasks_outside_bounds;
    }
    if (IsRobot(record.worker_id)) {
      metrics.robot_time_s = std::max(metrics.robot_time_s, *record.end_s - start_s_);
      metrics.safety_stop_time_s += record.safety_hold_s;
      metrics.robot_distance_rad += record.distance_rad;
    } else {
      metrics.human_time_s = std::max(metrics.human_time_s, *record.end_s - start_s_);
    }
  }
  metrics.process_time_s = std::max(metrics.robot_time_s, metrics.human_time_s);
  if (metrics.process_time_s > 0.0) {
    metrics.idle_time_percent = 100.0 * std::abs(metrics.robot_time_s - metrics.human_time_s) / metrics.process_time_s;
    metrics.concurrent_time_percent =
        100.0 * (std::min(metrics.robot_time_s, metrics.human_time_s) - metrics.safety_stop_time_s) / metrics.process_time_s;
  }
  metrics.replans = static_cast<int>(replans_.size());
  metrics.planning_latency_s = action_latency_s_;
  for (const ReplanRecord& replan : replans_) metrics.planning_latency_s += replan.latency_s;
  metrics.planned_makespan_s = initial_plan_.makespan_s;
  return metrics;
}

double Executive::NextDueS() const {
  if (state_ != ExecutionState::kRunning) return kInfinity;
  double next = kInfinity;
  for (const auto& [task, record] : records_) {
    auto in_plan = network_.tasks.find(task);
    if (in_plan == network_.tasks.end()) continue;
    const process::PlannedTask& planned = in_plan->second;
    switch (record.status) {
      case TaskStatus::kPending:
        // Tasks still waiting for others move on with a report, not with time.
        if (PredecessorsDone(task)) {
          next = std::min(next, std::max(origin_s_ + network_.network.Earliest(planned.start), record.retry_at_s));
        }
        break;
      case TaskStatus::kDispatched:
        next = std::min(next, origin_s_ + network_.network.Latest(planned.start) + 2 * options_.tolerance_s);
        if (options_.dispatch_timeout_s > 0.0) {
          next = std::min(next, record.dispatched_s + options_.dispatch_timeout_s + 2 * options_.tolerance_s);
        }
        break;
      case TaskStatus::kRunning:
        next = std::min(next, LatestEnd(planned) + 2 * options_.tolerance_s);
        break;
      case TaskStatus::kDone:
        break;
    }
  }
  return next;
}

}  // namespace tandem::execution
