#pragma once
// Validation of process models. INVALID_ARGUMENT when the model is malformed (the message names the field
// path and the value); FAILED_PRECONDITION when it is well formed but cannot be planned: a task no worker
// may do, a precedence cycle (named in order), or a maximum process time below the makespan lower bound.

#include "absl/status/status.h"
#include "core/model/process_model.h"

namespace tandem::model {

// The longest duration, delta or horizon a model may state: a day, far beyond any cell's process.
inline constexpr double kMaxDuration_s = 86400.0;

absl::Status ValidateProcessModel(const ProcessModel& model);

}  // namespace tandem::model
