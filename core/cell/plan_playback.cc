#include "core/cell/plan_playback.h"

#include <algorithm>

namespace tandem::cell {

absl::StatusOr<TrajectoryPlayback> PlaybackOf(const action::ActionPlan& plan, const std::vector<double>& start) {
  std::vector<TimedMovement> movements;
  for (const action::PlannedMovement& movement : plan.movements) {
    if (movement.trajectory.samples.empty()) {
      const std::vector<double>& at = movements.empty() ? start : movements.back().positions.back();
      movements.push_back({movement.name, {0.0, std::max(0.0, movement.duration_s)}, {at, at}});
      continue;
    }
    TimedMovement timed{movement.name, {}, {}};
    for (const motion::TrajectorySample& sample : movement.trajectory.samples) {
      timed.times_s.push_back(sample.time_s);
      timed.positions.push_back(sample.positions);
    }
    movements.push_back(std::move(timed));
  }
  return TrajectoryPlayback::Create(std::move(movements));
}

}  // namespace tandem::cell
