#include "server/joint_vector.h"

#include "core/robot/joint_vector.h"
#include "proto/convert/scene_convert.h"

namespace tandem::server {

using convert::FromProto;
using convert::ToProto;

absl::StatusOr<std::vector<double>> JointVectorFromProto(const robot::RobotModel& robot,
                                                         const v1::RobotConfiguration& configuration,
                                                         std::string_view field) {
  return robot::JointVector(robot, FromProto(configuration), field);
}

}  // namespace tandem::server
