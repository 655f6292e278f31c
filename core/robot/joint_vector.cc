#include "core/robot/joint_vector.h"

#include <algorithm>

#include "core/common/quote.h"
#include "core/common/str_cat.h"
#include "core/model/scene_validation.h"
#include "core/robot/kinematics.h"

namespace tandem::robot {

absl::StatusOr<std::vector<double>> JointVector(const RobotModel& robot, const model::RobotConfiguration& configuration,
                                                std::string_view field) {
  const auto& joints = robot.joints();
  std::vector<double> q(joints.size(), 0.0);
  if (configuration.joint_names.empty()) {
    if (configuration.positions.size() != joints.size()) {
      return absl::InvalidArgumentError(StrCat(field, ".positions: ", configuration.positions.size(), " values for ",
                                               robot.num_joints(), " joints; give one per joint in model order or name them"));
    }
    q = configuration.positions;
  } else {
    if (auto s = model::ValidateRobotConfiguration(configuration, field); !s.ok()) return s;
    std::vector<bool> given(joints.size(), false);
    for (size_t i = 0; i < configuration.joint_names.size(); ++i) {
      auto index = robot.FindJoint(configuration.joint_names[i]);
      if (!index) {
        return absl::InvalidArgumentError(StrCat(field, ".joint_names[", i, "]: ", Quoted(configuration.joint_names[i]),
                                                 " is not a joint of robot ", Quoted(robot.name())));
      }
      q[*index] = configuration.positions[i];
      given[*index] = true;
    }
    for (size_t j = 0; j < joints.size(); ++j) {
      if (!given[j]) return absl::InvalidArgumentError(StrCat(field, ": no position for joint ", Quoted(joints[j].name)));
    }
  }
  if (auto s = CheckJointPositions(joints, q); !s.ok()) return absl::InvalidArgumentError(StrCat(field, ": ", s.message()));
  return q;
}

}  // namespace tandem::robot
