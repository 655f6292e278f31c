#pragma once
// The executive (the paper's Task Plan Execution, sense-plan-act): dispatches a flexible process plan to
// its workers, takes their feedback, propagates every observed time through the plan's temporal network,
// plans each robot task's action when it is dispatched (online, against the scene as it is then), and
// replans the rest of the process when the plan can no longer be kept.
//
// Dispatch. A task is due when the tasks before it on its worker's timeline and its precedences have
// ended and its start window (as the observations so far have tightened it) has opened. A robot task's
// action is planned then; a human task is offered to the human's worker (an HMI). Its start is what the
// worker reports.
//
// Contingencies, each one an event of the history:
// - a duration inside its bounds: absorbed by the flexible plan, nothing to do;
// - a task running past its longest duration (a held schedule's: its planned end), starting after its
//   window closed, or an observed time the network cannot take: the rest of the process is replanned from
//   the current state (done tasks fixed, dispatched and running tasks kept first on their worker), as the
//   plan's strategy replans (ExecutiveOptions::replanning);
// - a refusal or a failure reported by a worker: the task is re-allocated to another worker the model
//   allows (by replanning without that worker for it), else the execution fails naming the task;
// - a robot action that cannot be planned: retried after a wait, a bounded number of times, then
//   re-allocated as above. One that cannot be planned beside human tasks under way (their reach may block
//   it) waits for them: the rest is replanned with it after them, so the robot does something else
//   meanwhile if the plan has it.
//
// Not thread-safe: one caller at a time (the service serializes its calls). Times are seconds on the
// executive's Clock, 0 at the start of the execution.

#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/action/action_planner.h"
#include "core/execution/clock.h"
#include "core/model/process_model.h"
#include "core/process/plan_network.h"
#include "core/process/process_planner.h"

namespace tandem::execution {

// What the robot's action planner is asked when a robot task is dispatched.
struct RobotActionRequest {
  std::string task_id;
  std::string worker_id;
  // The human tasks dispatched or under way at that moment (the human's posture depends on them).
  std::vector<std::string> concurrent_human_tasks;
};

// Plans a robot task's action on the current scene (e.g. the multi-goal planner of core/action).
class RobotActionPlanner {
 public:
  virtual ~RobotActionPlanner() = default;
  // An error means no action now (no path, the human in the way, no free object): the executive retries.
  virtual absl::StatusOr<action::ActionPlan> Plan(const RobotActionRequest& request) = 0;
};

// A task sent to its worker.
struct Dispatch {
  std::string task_id;
  std::string worker_id;
  // When it should start and may end, as the plan and the observations so far allow (execution time, s).
  model::TimeInterval start_window;
  model::TimeInterval end_window;
  // Robot tasks: the action planned for it at dispatch time.
  std::optional<action::ActionPlan> action;
};

enum class WorkerEventKind { kStarted, kFinished, kFailed, kRefused };

// The longest reason a worker may give, bytes: a line on an operator's screen, not a document (a 7 MB
// reason once made its execution too large to read back).
inline constexpr std::size_t kMaxWorkerReasonBytes = 1024;
std::string_view ToString(WorkerEventKind kind);

// What a worker reports about a task dispatched to it.
struct WorkerEvent {
  WorkerEventKind kind = WorkerEventKind::kStarted;
  std::string worker_id;
  std::string task_id;
  double time_s = 0.0;        // when it happened, on the execution's clock
  std::string object_id;      // kFinished: the object the worker used, if it knows
  double safety_hold_s = 0.0; // kFinished by a robot: time it was held by speed-and-separation monitoring
  std::string reason;         // kFailed, kRefused: why, in the worker's words; kept escaped (one line)
};

enum class ExecutionState { kRunning, kSucceeded, kFailed, kCancelled };
std::string_view ToString(ExecutionState state);

enum class ExecutionEventKind {
  kDispatched,
  kStarted,
  kFinished,
  kFailed,       // a worker reported a task failed
  kRefused,
  kOverrun,      // a task ran past its longest duration or started after its window
  kActionRetry,  // a robot action could not be planned; retried later
  kReallocated,  // a task moved away from a worker that refused or failed it
  kReplanned,
  kSucceeded,    // every task is done
  kAborted,      // the execution failed
  kCancelled,
  kReopened,     // a done task's result was undone (e.g. its cube taken out of its slot)
  kWithdrawn,    // a dispatched or running task's plan no longer held (its cube moved): stopped, to be redone
  kResumed,      // an interrupted execution goes on (ExecutiveOptions::resumed)
};
std::string_view ToString(ExecutionEventKind kind);

// One entry of an execution's history.
struct ExecutionEvent {
  double time_s = 0.0;
  ExecutionEventKind kind = ExecutionEventKind::kDispatched;
  std::string task_id;
  std::string worker_id;
  std::string detail;
};

enum class TaskStatus { kPending, kDispatched, kRunning, kDone };
std::string_view ToString(TaskStatus status);

// A task as the execution stands: its worker in the current plan, its current windows, what happened.
struct TaskProgress {
  std::string task_id;
  std::string worker_id;
  TaskStatus status = TaskStatus::kPending;
  model::TimeInterval start_window;  // execution time, s; as the current plan and observations allow
  model::TimeInterval end_window;
  std::optional<double> actual_start_s;
  std::optional<double> actual_end_s;
  // The object used, once done; before, a dispatched or running robot task's: the one its action picks.
  std::string object_id;
};

// One replan: when, how long its search took and how good its plan is.
struct ReplanRecord {
  double time_s = 0.0;
  double planning_time_s = 0.0;
  double latency_s = 0.0;      // charged to the execution's clock (PlanningLatency)
  double makespan_s = 0.0;     // expected, from time_s on
  double lower_bound_s = 0.0;  // of that makespan
};

// The paper's Experiment 3 indexes, from the recorded events (ExecutionMetrics in execution.proto).
struct ExecutionMetrics {
  double process_time_s = 0.0;  // ET_P = max(ET_R, ET_H)
  double robot_time_s = 0.0;    // ET_R: when the robots' last task ended
  double human_time_s = 0.0;    // ET_H: when the humans' last task ended
  double idle_time_percent = 0.0;        // IT = 100 |ET_R - ET_H| / ET_P
  double concurrent_time_percent = 0.0;  // CT = 100 (min(ET_R, ET_H) - ST) / ET_P
  double safety_stop_time_s = 0.0;       // ST: the robots' reported safety holds
  double robot_distance_rad = 0.0;       // joint-space length of the finished robot actions
  int replans = 0;
  double planned_makespan_s = 0.0;  // the initial plan's expected process time, to read ET_P against
  // Done tasks whose duration fell outside the bounds they were dispatched with (their worker's duration
  // in the plan's network, as the overrun check takes it), by more than ExecutiveOptions::tolerance_s.
  int tasks_outside_bounds = 0;
  // Planning time charged to the execution's clock (PlanningLatency): replans and robot actions.
  double planning_latency_s = 0.0;
};

// Whether planning costs execution time. A real clock runs on while the executive plans; a virtual one
// stands still, so an execution on it is free of planning time unless it is charged: a replan's tasks are
// then not dispatched before it is done, and a robot task does not start before its action is planned.
struct PlanningLatency {
  enum class Charge {
    kNone,
    kMeasured,  // the wall time each plan took
    kFixed,     // the times below, whatever the plans take (e.g. the paper's, to read a result against it)
  };
  Charge charge = Charge::kNone;
  double replan_s = 0.0;  // kFixed: per replan of the process
  double action_s = 0.0;  // kFixed: per robot action
};
std::string_view ToString(PlanningLatency::Charge charge);
// The longest latency that may be charged, s: ten minutes per plan is far past any planner a cell waits for.
inline constexpr double kMaxPlanningLatency_s = 600.0;
// INVALID_ARGUMENT naming the field (planning_latency.replan_s, .action_s) for a time that is not in
// [0, kMaxPlanningLatency_s].
absl::Status ValidatePlanningLatency(const PlanningLatency& latency);

struct ExecutiveOptions {
  // How the rest of the process is replanned: strategy and seed, and the search's bounds. The cell waits
  // for a replan, so its search stops within 1 % of the lower bound or after 90 ms, whichever comes first,
  // leaving the rest of 100 ms to building the remaining model and checking the new plan.
  //
  // The strategy also says how the plan is held, as each method's own executive would hold it:
  // - OPTIMIZED (and the other optimizing searches): flexible; replans warm-started from the current plan,
  //   improving on it.
  // - FEASIBLE: flexible; a replan repairs the current plan (its allocation and order kept, re-timed) and
  //   searches anew only when the plan no longer fits (a refusal, a failure).
  // - fixed_durations (FIXED_DURATION): the plan's schedule held (PlanNetworkOptions::held_schedule): each
  //   task dispatched at its planned start, a late end a violation; a replan from scratch, the first plan
  //   found (no warm start, no incumbent).
  process::ProcessPlanningOptions replanning = [] {
    process::ProcessPlanningOptions options;
    options.stop_gap = 0.01;
    return options;
  }();
  double replanning_budget_s = 0.09;
  std::int64_t replanning_max_nodes = 200000;
  // A robot action that cannot be planned is tried this many times in all, `retry_wait_s` apart.
  int robot_action_attempts = 3;
  // A task refused or failed by the only worker that may do it goes back to that worker in a replan, not
  // before retry_wait_s, up to this many attempts in all; then the execution fails.
  int sole_worker_attempts = 5;
  // Attempts made while a human task is under way count apart, up to this many: the human's reach may be
  // what blocks the action, and it ends.
  int robot_action_attempts_beside_human = 20;
  double retry_wait_s = 2.0;
  // A task dispatched and not started this long after (clock time) is taken back as refused by its worker
  // and re-allocated as a refusal would be; 0: never (the start window alone decides).
  double dispatch_timeout_s = 0.0;
  // Observed times may differ from the network's bounds by this much (clock skew, rounding), seconds.
  double tolerance_s = 1e-3;
  // A worker's clock may run this far behind or ahead of the executive's (a real cell's clocks are not
  // one): a report that early before its task's dispatch or start is taken at that dispatch or start, one
  // that far ahead of now is taken now.
  double worker_clock_skew_s = 0.0;
  // Planning time on the execution's clock; for a virtual clock (a real one charges it by itself).
  PlanningLatency latency;
  // Called before a FINISHED report is taken, with the task as it would be done (its object_id the
  // worker's or the robot action's, empty if neither names one): an error refuses the report, nothing
  // changed (e.g. a cube the slot does not accept, one placed elsewhere or carried by another worker).
  std::function<absl::Status(const TaskProgress&)> check_used_object;
  // Called when a task is done (e.g. to record the cube in its slot in the scene); returns the object the
  // task used as recorded (the worker's, the robot action's, or one the callee chose), empty if none. An
  // error (the record could not be stored) refuses the report: the task stays running.
  std::function<absl::StatusOr<std::string>(const TaskProgress&)> on_task_done;
  // Set when this executive continues an interrupted execution (ResumedModel's model): what it goes on
  // with, logged as the first event (kResumed).
  std::optional<std::string> resumed;
};

class Executive {
 public:
  // Starts executing `plan` (made for `model`, e.g. by PlanProcess); the plan's time 0 is clock.NowS().
  // INVALID_ARGUMENT when the model or the plan is malformed (model::ValidateProcessPlan: a NaN or
  // inverted window); FAILED_PRECONDITION when the plan is not one of the model (process::BuildPlanNetwork's
  // reasons). `clock` and `robot_planner` must outlive it.
  static absl::StatusOr<std::unique_ptr<Executive>> Start(model::ProcessModel model, model::ProcessPlan plan,
                                                          const Clock& clock, RobotActionPlanner& robot_planner,
                                                          ExecutiveOptions options = {});

  // Does what is due at clock.NowS(): detects overruns and late starts (and replans), plans and
  // dispatches every task that is due. Returns the dispatches to send, in order.
  std::vector<Dispatch> Step();

  // A worker's report. Nothing changes on error: FAILED_PRECONDITION when the execution has ended, the
  // task is not dispatched to or running on that worker as the event requires (FINISHED before STARTED,
  // a second FINISHED, ...); INVALID_ARGUMENT for an unknown worker or task, a time that is not finite,
  // in the future, or before the task was dispatched or started (by more than worker_clock_skew_s), a
  // reason longer than kMaxWorkerReasonBytes.
  absl::Status Report(const WorkerEvent& reported);
  // What Report would answer if `event` came when the clock reads `at_s`, changing nothing; a virtual
  // clock is moved to a report's time only once the report is known to be taken.
  absl::Status Check(const WorkerEvent& event, double at_s) const;

  // Ends the execution as cancelled (its workers are to be told to stop). No effect once it has ended.
  void Cancel(const std::string& reason);

  // A dispatched or running task's plan no longer holds (e.g. the cube its robot action picks moved): it
  // is pending again and the rest of the process is replanned, its worker kept (the task is still its to
  // do, with a new plan). Its worker is to be told to stop it. FAILED_PRECONDITION when the execution has
  // ended or the task is neither dispatched nor running; INVALID_ARGUMENT for an unknown task.
  absl::Status Withdraw(const std::string& task_id, const std::string& why);

  // A done task must be done again (its result is gone, e.g. its cube left its slot): it is pending again
  // and the rest of the process is replanned. FAILED_PRECONDITION when the execution has ended or the task
  // is not done; INVALID_ARGUMENT for an unknown task.
  absl::Status Reopen(const std::string& task_id, const std::string& why);

  ExecutionState state() const { return state_; }
  // Why the execution failed or was cancelled; empty otherwise.
  const std::string& failure() const { return failure_; }
  const std::vector<ExecutionEvent>& history() const { return history_; }
  const std::vector<ReplanRecord>& replans() const { return replans_; }
  // The current plan (its times relative to plan_origin_s()) and the model it was made for.
  const model::ProcessPlan& plan() const { return plan_; }
  // The plan Start was given, never replaced by a replan; its time 0 is the execution's start (the first
  // plan_origin_s()).
  const model::ProcessPlan& initial_plan() const { return initial_plan_; }
  double plan_origin_s() const { return origin_s_; }
  std::vector<TaskProgress> Progress() const;
  ExecutionMetrics Metrics() const;
  // The process still to do at `now_s`, as a replan then would plan it (a model PlanProcess takes): done
  // tasks gone, dispatched and running ones kept on their workers with what is left of their durations.
  absl::StatusOr<model::ProcessModel> RemainingModel(double now_s) const;
  // The next time at which Step() may have something to do without a new report: a window opening, a
  // retry, a duration running out. +infinity when only a report can move the execution on.
  double NextDueS() const;

 private:
  struct TaskRecord {
    TaskStatus status = TaskStatus::kPending;
    std::string worker_id;  // in the current plan
    double dispatched_s = 0.0;
    std::optional<double> start_s;
    std::optional<double> end_s;
    int failed_attempts = 0;  // robot actions that could not be planned, since the last success
    int failed_attempts_beside_human = 0;  // of those, made while a human task was under way
    double retry_at_s = 0.0;
    double distance_rad = 0.0;
    double safety_hold_s = 0.0;
    std::string object_id;         // the object used, once done
    std::string action_object_id;  // a robot task's: the object its dispatched action picks
    model::TimeInterval duration_bounds;  // the duration the plan it was last dispatched under allows
  };

  // The report as it would be taken at `now` (its time clamped to the task's dispatch or start and to
  // now), or why it would not be.
  absl::StatusOr<WorkerEvent> Checked(const WorkerEvent& reported, double now) const;

  Executive(model::ProcessModel model, const Clock& clock, RobotActionPlanner& robot_planner, ExecutiveOptions options);

  // Makes `plan` (of `planned_model`) the current plan from `origin_s`, no task but those under way
  // starting before `release_s` after it.
  absl::Status Adopt(const model::ProcessModel& planned_model, model::ProcessPlan plan, double origin_s,
                     double release_s = 0.0);
  // The latency to charge for a plan that took `measured_s` of wall time, `fixed_s` under Charge::kFixed.
  double Latency(double measured_s, double fixed_s) const;
  // Replans every task not done from `now_s`; on failure the execution fails.
  void Replan(double now_s, const std::string& why);
  // The record of `task_id` to reopen or withdraw (`what`): FAILED_PRECONDITION once the execution has
  // ended, INVALID_ARGUMENT for an unknown task.
  absl::StatusOr<TaskRecord*> RecordToRedo(const std::string& task_id, std::string_view what);
  // `task_id` is to be done again by its worker: its record cleared (the worker kept), the event `kind`
  // logged, the rest replanned ("<task> <done_as>: <why>").
  void Redo(const std::string& task_id, ExecutionEventKind kind, const std::string& why, std::string_view done_as);
  // `task` is taken back from its worker (it refused or failed it, or never started it): pending again,
  // then re-allocated.
  void TakeBack(const std::string& task, double now_s, const std::string& why);
  // Moves `task` away from its current worker (who refused or failed it): replans, or fails if no other
  // worker may do it.
  void Reallocate(const std::string& task, double now_s, const std::string& why);
  void Fail(double now_s, const std::string& why);
  // Adds the observation `point` at `time_s`; false if the network cannot take it.
  bool Observe(temporal::TimePoint point, double time_s);
  // Adds the observation `point` at `t`, seconds from `network`'s origin, within the tolerance of its window.
  bool ObserveAt(temporal::TemporalNetwork& network, temporal::TimePoint point, double t) const;
  bool IsDue(const std::string& task, double now_s) const;
  // The tasks before `task` on its worker's timeline and by precedence have ended.
  bool PredecessorsDone(const std::string& task) const;
  std::optional<Dispatch> DispatchTask(const std::string& task, double now_s);
  TaskProgress ProgressOf(const std::string& task) const;
  void Log(double time_s, ExecutionEventKind kind, const std::string& task, const std::string& worker,
           std::string detail = {});
  bool IsRobot(const std::string& worker) const;
  // The latest a running task may end: when its longest duration runs out (its end is observed), or the
  // latest its network allows (its end is chosen: a held schedule's planned end).
  double LatestEnd(const process::PlannedTask& task) const;

  const model::ProcessModel model_;
  const Clock& clock_;
  RobotActionPlanner& robot_planner_;
  const ExecutiveOptions options_;
  std::map<std::string, const model::Worker*> workers_;
  std::map<std::string, const model::Task*> tasks_;
  std::vector<model::Precedence> task_precedences_;  // the model's, between tasks (targets expanded)

  ExecutionState state_ = ExecutionState::kRunning;
  std::string failure_;
  std::vector<ExecutionEvent> history_;
  std::map<std::string, TaskRecord> records_;
  std::map<std::string, std::set<std::string>> excluded_workers_;  // task -> workers that refused or failed it
  std::map<std::string, int> given_back_;  // task -> times given back to its only worker
  // Robot task -> the human tasks beside which its action could not be planned: it waits for them.
  std::map<std::string, std::set<std::string>> waits_for_;
  model::ProcessPlan initial_plan_;
  model::ProcessPlan plan_;
  process::PlanNetwork network_;
  double start_s_ = 0.0;   // clock time of the execution's start
  double origin_s_ = 0.0;  // clock time of the current plan's time 0
  std::vector<ReplanRecord> replans_;
  double action_latency_s_ = 0.0;  // charged for robot actions so far
};

}  // namespace tandem::execution
