#pragma once
// Plays a robot action's movements back in time, as a robot controller executes a timed joint trajectory,
// at a speed the caller scales from one instant to the next (speed-and-separation monitoring).

#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace tandem::cell {

// One movement: configurations (the robot model's joint order) reached at times from its start.
struct TimedMovement {
  std::string name;  // e.g. "pick", "close_gripper"
  std::vector<double> times_s;
  std::vector<std::vector<double>> positions;
};

class TrajectoryPlayback {
 public:
  // INVALID_ARGUMENT naming the movement for one without points, times that are not finite or go back, or
  // points whose size differs from the first one's.
  static absl::StatusOr<TrajectoryPlayback> Create(std::vector<TimedMovement> movements);

  // The configuration `trajectory_time_s` into the action (clamped to its ends), linear between points.
  std::vector<double> PositionAt(double trajectory_time_s) const;
  // The movement under way at that time; the last one at the end.
  const std::string& MovementAt(double trajectory_time_s) const;
  // Planned duration of the whole action, seconds.
  double duration_s() const { return duration_s_; }

 private:
  struct Piece {
    double start_s;  // of the movement in the action
    TimedMovement movement;
  };
  explicit TrajectoryPlayback(std::vector<Piece> pieces, double duration_s)
      : pieces_(std::move(pieces)), duration_s_(duration_s) {}
  const Piece& PieceAt(double trajectory_time_s) const;

  std::vector<Piece> pieces_;
  double duration_s_ = 0.0;
};

}  // namespace tandem::cell
