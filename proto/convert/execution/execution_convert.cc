#include "proto/convert/execution/execution_convert.h"

#include "core/common/str_cat.h"
#include "proto/convert/execution/action_convert.h"
#include "proto/convert/process_convert.h"

namespace tandem::convert {

v1::ExecutionState ToProto(execution::ExecutionState state) {
  switch (state) {
    case execution::ExecutionState::kRunning: return v1::EXECUTION_STATE_RUNNING;
    case execution::ExecutionState::kSucceeded: return v1::EXECUTION_STATE_SUCCEEDED;
    case execution::ExecutionState::kFailed: return v1::EXECUTION_STATE_FAILED;
    case execution::ExecutionState::kCancelled: return v1::EXECUTION_STATE_CANCELLED;
  }
  return v1::EXECUTION_STATE_UNSPECIFIED;
}

v1::ExecutionEventKind ToProto(execution::ExecutionEventKind kind) {
  // Named one by one, never by position: a kind added to either enum cannot shift the others.
  using Kind = execution::ExecutionEventKind;
  switch (kind) {
    case Kind::kDispatched: return v1::EXECUTION_EVENT_KIND_DISPATCHED;
    case Kind::kStarted: return v1::EXECUTION_EVENT_KIND_STARTED;
    case Kind::kFinished: return v1::EXECUTION_EVENT_KIND_FINISHED;
    case Kind::kFailed: return v1::EXECUTION_EVENT_KIND_FAILED;
    case Kind::kRefused: return v1::EXECUTION_EVENT_KIND_REFUSED;
    case Kind::kOverrun: return v1::EXECUTION_EVENT_KIND_OVERRUN;
    case Kind::kActionRetry: return v1::EXECUTION_EVENT_KIND_ACTION_RETRY;
    case Kind::kReallocated: return v1::EXECUTION_EVENT_KIND_REALLOCATED;
    case Kind::kReplanned: return v1::EXECUTION_EVENT_KIND_REPLANNED;
    case Kind::kSucceeded: return v1::EXECUTION_EVENT_KIND_SUCCEEDED;
    case Kind::kAborted: return v1::EXECUTION_EVENT_KIND_ABORTED;
    case Kind::kCancelled: return v1::EXECUTION_EVENT_KIND_CANCELLED;
    case Kind::kReopened: return v1::EXECUTION_EVENT_KIND_REOPENED;
    case Kind::kWithdrawn: return v1::EXECUTION_EVENT_KIND_WITHDRAWN;
    case Kind::kResumed: return v1::EXECUTION_EVENT_KIND_RESUMED;
  }
  return v1::EXECUTION_EVENT_KIND_UNSPECIFIED;
}

absl::StatusOr<execution::PlanningLatency> FromProto(const v1::PlanningLatency& latency) {
  using Charge = execution::PlanningLatency::Charge;
  execution::PlanningLatency out;
  out.replan_s = latency.replan_s();
  out.action_s = latency.action_s();
  switch (latency.charge()) {
    case v1::PlanningLatency::CHARGE_UNSPECIFIED:
    case v1::PlanningLatency::CHARGE_NONE: out.charge = Charge::kNone; return out;
    case v1::PlanningLatency::CHARGE_MEASURED: out.charge = Charge::kMeasured; return out;
    case v1::PlanningLatency::CHARGE_FIXED: out.charge = Charge::kFixed; return out;
    default: break;
  }
  return absl::InvalidArgumentError(
      StrCat("planning_latency.charge: unknown enum value ", static_cast<int>(latency.charge())));
}

v1::TaskStatus ToProto(execution::TaskStatus status) {
  switch (status) {
    case execution::TaskStatus::kPending: return v1::TASK_STATUS_PENDING;
    case execution::TaskStatus::kDispatched: return v1::TASK_STATUS_DISPATCHED;
    case execution::TaskStatus::kRunning: return v1::TASK_STATUS_RUNNING;
    case execution::TaskStatus::kDone: return v1::TASK_STATUS_DONE;
  }
  return v1::TASK_STATUS_UNSPECIFIED;
}

v1::ExecutionMetrics ToProto(const execution::ExecutionMetrics& metrics) {
  v1::ExecutionMetrics out;
  out.set_process_time_s(metrics.process_time_s);
  out.set_robot_time_s(metrics.robot_time_s);
  out.set_human_time_s(metrics.human_time_s);
  out.set_idle_time_percent(metrics.idle_time_percent);
  out.set_concurrent_time_percent(metrics.concurrent_time_percent);
  out.set_safety_stop_time_s(metrics.safety_stop_time_s);
  out.set_robot_distance_rad(metrics.robot_distance_rad);
  out.set_replans(metrics.replans);
  out.set_planned_makespan_s(metrics.planned_makespan_s);
  out.set_tasks_outside_bounds(metrics.tasks_outside_bounds);
  out.set_planning_latency_s(metrics.planning_latency_s);
  return out;
}

v1::TaskProgress ToProto(const execution::TaskProgress& progress) {
  v1::TaskProgress out;
  out.set_task_id(progress.task_id);
  out.set_worker_id(progress.worker_id);
  out.set_status(ToProto(progress.status));
  *out.mutable_start_window() = ToProto(progress.start_window);
  *out.mutable_end_window() = ToProto(progress.end_window);
  out.set_actual_start_s(progress.actual_start_s.value_or(-1.0));
  out.set_actual_end_s(progress.actual_end_s.value_or(-1.0));
  out.set_object_id(progress.object_id);
  return out;
}

v1::ExecutionEvent ToProto(const execution::ExecutionEvent& event) {
  v1::ExecutionEvent out;
  out.set_time_s(event.time_s);
  out.set_kind(ToProto(event.kind));
  out.set_task_id(event.task_id);
  out.set_worker_id(event.worker_id);
  out.set_detail(event.detail);
  return out;
}

v1::ConnectWorkerResponse ToProto(const execution::Dispatch& dispatch, const std::vector<std::string>& joint_names) {
  v1::ConnectWorkerResponse out;
  out.set_task_id(dispatch.task_id);
  *out.mutable_start_window() = ToProto(dispatch.start_window);
  *out.mutable_end_window() = ToProto(dispatch.end_window);
  if (dispatch.action) {
    out.set_object_id(dispatch.action->object_id);
    for (const auto& movement : dispatch.action->movements) *out.add_movements() = ToProto(movement, joint_names);
  }
  return out;
}

absl::StatusOr<execution::WorkerEvent> FromProto(const v1::ConnectWorkerRequest& request) {
  execution::WorkerEvent event;
  switch (request.event()) {
    case v1::TASK_EVENT_KIND_STARTED: event.kind = execution::WorkerEventKind::kStarted; break;
    case v1::TASK_EVENT_KIND_FINISHED: event.kind = execution::WorkerEventKind::kFinished; break;
    case v1::TASK_EVENT_KIND_FAILED: event.kind = execution::WorkerEventKind::kFailed; break;
    case v1::TASK_EVENT_KIND_REFUSED: event.kind = execution::WorkerEventKind::kRefused; break;
    default:
      return absl::InvalidArgumentError(StrCat("event: ", static_cast<int>(request.event()),
                                               " is not STARTED, FINISHED, FAILED or REFUSED"));
  }
  event.worker_id = request.worker_id();
  event.task_id = request.task_id();
  event.time_s = request.time_s();
  event.object_id = request.object_id();
  event.safety_hold_s = request.safety_hold_s();
  event.reason = request.message();
  return event;
}

}  // namespace tandem::convert
