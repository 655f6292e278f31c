#include "core/cell/trajectory_playback.h"

#include <algorithm>
#include <cmath>

#include "core/common/str_cat.h"

namespace tandem::cell {

absl::StatusOr<TrajectoryPlayback> TrajectoryPlayback::Create(std::vector<TimedMovement> movements) {
  std::vector<Piece> pieces;
  double start_s = 0.0;
  size_t dof = 0;
  for (size_t m = 0; m < movements.size(); ++m) {
    TimedMovement& movement = movements[m];
    const std::string field = StrCat("movements[", m, "] (", movement.name, ")");
    if (movement.positions.empty() || movement.positions.size() != movement.times_s.size()) {
      return absl::InvalidArgumentError(StrCat(field, ": ", movement.positions.size(), " points and ",
                                               movement.times_s.size(), " times; it needs at least one of each, as many"));
    }
    if (dof == 0) dof = movement.positions.front().size();
    for (size_t i = 0; i < movement.positions.size(); ++i) {
      const double t = movement.times_s[i];
      if (!std::isfinite(t) || t < 0.0 || (i > 0 && t < movement.times_s[i - 1])) {
        return absl::InvalidArgumentError(StrCat(field, ".times_s[", i, "]: ", t, " is not a time after the previous one"));
      }
      if (movement.positions[i].size() != dof || dof == 0) {
        return absl::InvalidArgumentError(
            StrCat(field, ".positions[", i, "]: ", movement.positions[i].size(), " values, expected ", dof));
      }
    }
    const double duration = movement.times_s.back();
    pieces.push_back({start_s, std::move(movement)});
    start_s += duration;
  }
  if (pieces.empty()) return absl::InvalidArgumentError("movements: an action needs at least one movement");
  return TrajectoryPlayback(std::move(pieces), start_s);
}

const TrajectoryPlayback::Piece& TrajectoryPlayback::PieceAt(double trajectory_time_s) const {
  // The last piece starting at or before the time; a zero-length piece is passed over by the next one.
  auto after = std::upper_bound(pieces_.begin(), pieces_.end(), trajectory_time_s,
                                [](double t, const Piece& piece) { return t < piece.start_s; });
  return after == pieces_.begin() ? pieces_.front() : *std::prev(after);
}

std::vector<double> TrajectoryPlayback::PositionAt(double trajectory_time_s) const {
  const Piece& piece = PieceAt(std::clamp(trajectory_time_s, 0.0, duration_s_));
  const TimedMovement& movement = piece.movement;
  const double t = std::clamp(trajectory_time_s - piece.start_s, 0.0, movement.times_s.back());
  const auto next = std::upper_bound(movement.times_s.begin(), movement.times_s.end(), t);
  if (next == movement.times_s.end()) return movement.positions.back();
  const size_t j = static_cast<size_t>(next - movement.times_s.begin());
  if (j == 0) return movement.positions.front();
  const double t0 = movement.times_s[j - 1];
  const double span = movement.times_s[j] - t0;
  const double fraction = span > 0.0 ? (t - t0) / span : 1.0;
  std::vector<double> q(movement.positions[j].size());
  for (size_t k = 0; k < q.size(); ++k) {
    q[k] = movement.positions[j - 1][k] + fraction * (movement.positions[j][k] - movement.positions[j - 1][k]);
  }
  return q;
}

const std::string& TrajectoryPlayback::MovementAt(double trajectory_time_s) const {
  return PieceAt(std::clamp(trajectory_time_s, 0.0, duration_s_)).movement.name;
}

}  // namespace tandem::cell
