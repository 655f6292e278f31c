#pragma once
// How an execution is shown: its state, each task's planned window next to what happened, the metrics and
// a Gantt chart of what happened (terminal, SVG). Shared by `tandem exec` and the simulated cell.

#include <string>

#include "tandem/v1/execution.pb.h"

namespace tandem::client {

std::string StateName(v1::ExecutionState state);      // "SUCCEEDED"
std::string TaskStatusName(v1::TaskStatus status);    // "DONE"
// What happened, as a plan: each worker's tasks over their actual (or, not yet done, current) spans; `end`
// is set to the latest of them.
v1::ProcessPlan ActualTimelines(const v1::Execution& execution, double* end);
// One line: ET_P beside the planned makespan, the other indexes, replans and tasks outside their bounds.
void PrintMetrics(const v1::ExecutionMetrics& metrics);
// The state line, each task's planned window next to what happened, and the metrics.
void PrintTasks(const v1::Execution& execution);
// PrintTasks and the Gantt chart of what happened; also as SVG into `svg_file` unless it is empty.
void PrintExecution(const v1::Execution& execution, const std::string& svg_file);

}  // namespace tandem::client
