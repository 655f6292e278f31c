#pragma once
// Conversion between the API's process messages (tandem.v1 ProcessModel, ProcessPlan) and the core's
// process types. Enum numbers the API does not define are rejected with the field path.

#include <string_view>

#include "absl/status/statusor.h"
#include "core/model/process_model.h"
#include "tandem/v1/process.pb.h"

namespace tandem::convert {

absl::StatusOr<model::ProcessModel> FromProto(const v1::ProcessModel& process);
v1::ProcessModel ToProto(const model::ProcessModel& process);
v1::ProcessPlan ToProto(const model::ProcessPlan& plan);
v1::TimeInterval ToProto(const model::TimeInterval& interval);
// INVALID_ARGUMENT naming the field of an unknown enum value; whether the plan fits a model is the
// executive's check (process::BuildPlanNetwork).
absl::StatusOr<model::ProcessPlan> FromProto(const v1::ProcessPlan& plan);

}  // namespace tandem::convert
