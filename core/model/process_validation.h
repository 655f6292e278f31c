#pragma once
// Validation of process models. INVALID_ARGUMENT when the model is malformed (the message names the field
// path and the value); FAILED_PRECONDITION when it is well formed but cannot be planned: a task no worker
// may do, a precedence cycle (named in order), or a maximum process time below the makespan lower bound.

#include <cstddef>

#include "absl/status/status.h"
#include "core/model/process_model.h"

namespace tandem::model {

// The longest duration, delta or horizon a model may state: a day, far beyond any cell's process.
inline constexpr double kMaxDuration_s = 86400.0;
// Caps on one model, refused before any planning: the planner's memory grows with the square of the task
// count (a 5000-task chain peaked at 3 GB), and a cell has tens of tasks and a handful of workers.
inline constexpr std::size_t kMaxTasks = 1000;
inline constexpr std::size_t kMaxWorkers = 32;
inline constexpr std::size_t kMaxPrecedences = 10000;
inline constexpr std::size_t kMaxSynergyEntries = 100000;
// ... and the (robot, human) worker pairs the synergy entries expand to (100000 entries over 16 robots and
// 16 humans made 25.6 million overlap costs, 9 s and 1.2 GB before the search began).
inline constexpr std::size_t kMaxSynergyPairs = 250000;

absl::Status ValidateProcessModel(const ProcessModel& model);

// The latest time a plan may state, seconds from its origin: far beyond any cell's process.
inline constexpr double kMaxPlanTime_s = 1e7;

// A plan as a caller gives it (StartExecution's): every window, duration and expected time in
// [0, kMaxPlanTime_s] and ordered (lower <= upper, expected start <= expected end), an upper bound +infinity
// where the window is open (a model without max_process_time_s); the objectives finite.
// Whether it is a plan of its model is process::BuildPlanNetwork's to say.
absl::Status ValidateProcessPlan(const ProcessPlan& plan);

}  // namespace tandem::model
