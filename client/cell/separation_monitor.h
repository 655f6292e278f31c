#pragma once
// Speed-and-separation monitoring (ISO/TS 15066 style): the robot's speed as a function of its minimum
// distance to the human. Full speed beyond the slowdown distance, a linear slowdown below it, a protective
// hold at or below the protective distance.

#include "absl/status/status.h"

namespace tandem::cell {

struct SeparationMonitorOptions {
  // The protective separation distance: the robot must not move while the human is this close, metres.
  // ISO/TS 15066 derives it from the human's approach speed over the robot's stopping time plus an
  // intrusion margin; in this cell the human and the robot share the mosaic, so the default is the
  // intrusion margin of a hand (5 cm) with the robot's speed already reduced near the human.
  double protective_distance_m = 0.05;
  // Beyond this the robot runs at full speed, metres.
  double slowdown_distance_m = 0.30;
};

// INVALID_ARGUMENT naming the option when a distance is not finite, the protective one is negative, or the
// slowdown distance does not exceed it.
absl::Status ValidateSeparationMonitorOptions(const SeparationMonitorOptions& options);

// The fraction of its planned speed the robot may move at, in [0, 1], at `distance_m` from the human
// (+infinity: nobody near).
double SpeedScale(const SeparationMonitorOptions& options, double distance_m);

}  // namespace tandem::cell
