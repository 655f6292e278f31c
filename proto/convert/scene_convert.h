#pragma once
// Conversion between the API's scene messages (tandem.v1) and the core's plain scene types. Conversion
// only maps representations; the core's validation judges the values. Enum numbers the API does not
// define are rejected here, with the field path, since the core types cannot hold them.

#include <string_view>

#include "absl/status/statusor.h"
#include "core/model/scene.h"
#include "tandem/v1/scene.pb.h"

namespace tandem::convert {

model::Pose FromProto(const v1::Pose& pose);  // an absent orientation is the identity
model::Tags FromProto(const google::protobuf::Map<std::string, std::string>& tags);
absl::StatusOr<model::Object> FromProto(const v1::Object& object, std::string_view field);
model::Slot FromProto(const v1::Slot& slot);
model::RobotConfiguration FromProto(const v1::RobotConfiguration& robot);
model::HumanState FromProto(const v1::HumanState& human);
absl::StatusOr<model::Scene> FromProto(const v1::Scene& scene);
// ObjectState of a request filter: UNSPECIFIED stays unspecified (any state).
absl::StatusOr<model::ObjectState> StateFilterFromProto(v1::ObjectState state, std::string_view field);

v1::Pose ToProto(const model::Pose& pose);
v1::Object ToProto(const model::Object& object);
v1::Slot ToProto(const model::Slot& slot);
v1::RobotConfiguration ToProto(const model::RobotConfiguration& robot);
v1::HumanState ToProto(const model::HumanState& human);
v1::Scene ToProto(const model::Scene& scene);

}  // namespace tandem::convert
