#include "client/cell/action_playback.h"

#include "proto/convert/execution/action_convert.h"

namespace tandem::cell {

absl::StatusOr<TrajectoryPlayback> PlaybackOf(const google::protobuf::RepeatedPtrField<v1::Movement>& action,
                                              const robot::RobotModel& robot, const std::vector<double>& start) {
  const std::vector<std::string> joint_names = robot.joint_names();
  std::vector<TimedMovement> movements;
  for (const v1::Movement& message : action) {
    auto movement = convert::FromProto(message, joint_names);
    if (!movement.ok()) return movement.status();
    if (movement->trajectory.samples.empty()) {
      const std::vector<double>& at = movements.empty() ? start : movements.back().positions.back();
      movements.push_back({movement->name, {0.0, movement->duration_s}, {at, at}});
      continue;
    }
    TimedMovement timed{movement->name, {}, {}};
    for (motion::TrajectorySample& sample : movement->trajectory.samples) {
      timed.times_s.push_back(sample.time_s);
      timed.positions.push_back(std::move(sample.positions));
    }
    movements.push_back(std::move(timed));
  }
  return TrajectoryPlayback::Create(std::move(movements));
}

}  // namespace tandem::cell
