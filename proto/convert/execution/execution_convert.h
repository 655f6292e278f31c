#pragma once
// The executive's types as the API's (execution.proto) and back.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/execution/executive.h"
#include "tandem/v1/execution.pb.h"

namespace tandem::convert {

v1::ExecutionState ToProto(execution::ExecutionState state);
v1::ExecutionEventKind ToProto(execution::ExecutionEventKind kind);
v1::TaskStatus ToProto(execution::TaskStatus status);
v1::ExecutionMetrics ToProto(const execution::ExecutionMetrics& metrics);
v1::TaskProgress ToProto(const execution::TaskProgress& progress);
v1::ExecutionEvent ToProto(const execution::ExecutionEvent& event);
// `joint_names` in the robot model's order, for a robot task's movements.
v1::ConnectWorkerResponse ToProto(const execution::Dispatch& dispatch, const std::vector<std::string>& joint_names);

// INVALID_ARGUMENT naming the field for an unknown charge; the times are the executive's to check.
absl::StatusOr<execution::PlanningLatency> FromProto(const v1::PlanningLatency& latency);

// A worker's report (STARTED, FINISHED, FAILED or REFUSED); INVALID_ARGUMENT naming the field otherwise.
absl::StatusOr<execution::WorkerEvent> FromProto(const v1::ConnectWorkerRequest& request);

}  // namespace tandem::convert
