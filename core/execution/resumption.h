#pragma once
// What an interrupted execution resumes with (ExecutionService.ResumeExecution): the tasks done before the
// server stopped stay done, every other task (those under way then too: nobody knows how far they got)
// is planned again, and a precedence's gap after a done task is what is left of it.

#include <map>
#include <string>

#include "absl/status/statusor.h"
#include "core/model/process_model.h"

namespace tandem::execution {

// `model` without the tasks `done` (task id -> when it ended, execution time), with the targets they leave
// empty, their synergy entries and their precedences gone; a precedence from a done task becomes a release
// of the later task at its gap after that end, from `now_s` on. NOT_FOUND naming a done task the model
// lacks; FAILED_PRECONDITION when every task is done (nothing to resume).
absl::StatusOr<model::ProcessModel> ResumedModel(const model::ProcessModel& model,
                                                 const std::map<std::string, double>& done, double now_s);

}  // namespace tandem::execution
