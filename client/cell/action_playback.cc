#include "client/cell/action_playback.h"

#include <algorithm>

#include "core/common/str_cat.h"

namespace tandem::cell {

absl::StatusOr<TrajectoryPlayback> PlaybackOf(const google::protobuf::RepeatedPtrField<v1::Movement>& action,
                                              const robot::RobotModel& robot, const std::vector<double>& start) {
  std::vector<TimedMovement> movements;
  for (const v1::Movement& movement : action) {
    if (movement.trajectory().points().empty()) {
      const std::vector<double>& at = movements.empty() ? start : movements.back().positions.back();
      movements.push_back({movement.name(), {0.0, std::max(0.0, movement.duration_s())}, {at, at}});
      continue;
    }
    const v1::JointTrajectory& trajectory = movement.trajectory();
    std::vector<int> index;  // model joint -> trajectory column
    for (const robot::Joint& joint : robot.joints()) {
      const auto found = std::find(trajectory.joint_names().begin(), trajectory.joint_names().end(), joint.name);
      if (found == trajectory.joint_names().end()) {
        return absl::InvalidArgumentError(StrCat("movement ", movement.name(), ": no joint ", joint.name));
      }
      index.push_back(static_cast<int>(found - trajectory.joint_names().begin()));
    }
    TimedMovement timed{movement.name(), {}, {}};
    for (const v1::TrajectoryPoint& point : trajectory.points()) {
      std::vector<double> q;
      for (int column : index) {
        if (column >= point.positions_size()) {
          return absl::InvalidArgumentError(StrCat("movement ", movement.name(), ": a point has ", point.positions_size(), " positions"));
        }
        q.push_back(point.positions(column));
      }
      timed.times_s.push_back(point.time_from_start_s());
      timed.positions.push_back(std::move(q));
    }
    movements.push_back(std::move(timed));
  }
  return TrajectoryPlayback::Create(std::move(movements));
}

}  // namespace tandem::cell
