#pragma once
// Speed-and-separation monitoring (ISO/TS 15066 style): the robot's speed as a function of its minimum
// distance to the human. Full speed beyond the slowdown distance, a linear slowdown below it, a protective
// hold at or below the protective distance.

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/cell/trajectory_playback.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_types.h"
#include "core/model/scene.h"
#include "core/robot/robot_model.h"

namespace tandem::cell {

struct SeparationMonitorOptions {
  // The protective separation distance: the robot must not move while the human is this close, metres.
  // ISO/TS 15066 derives it from the human's approach speed over the robot's stopping time plus an
  // intrusion margin; in this cell the human and the robot share the mosaic, so the default is the
  // intrusion margin of a hand (5 cm) with the robot's speed already reduced near the human.
  double protective_distance_m = 0.05;
  // Beyond this the robot runs at full speed, metres.
  double slowdown_distance_m = 0.30;
  // The reduced speed at the protective distance, as a fraction of full speed; in (0, 1]. Between the two
  // distances the speed falls linearly to it. Not zero: a speed ramping to zero would let the robot crawl
  // towards the protective distance forever instead of reaching it and stopping.
  double reduced_speed_fraction = 0.1;
};

// INVALID_ARGUMENT naming the option when a distance is not finite, the protective one is negative, or the
// slowdown distance does not exceed it.
absl::Status ValidateSeparationMonitorOptions(const SeparationMonitorOptions& options);

// The fraction of its planned speed the robot may move at, in [0, 1], at `distance_m` from the human
// (+infinity: nobody near).
double SpeedScale(const SeparationMonitorOptions& options, double distance_m);

// One step of a robot's trajectory under monitoring.
struct MonitoredStep {
  double progress_s = 0.0;        // into the trajectory, after the step
  std::vector<double> q;          // the configuration after the step
  double scale = 0.0;             // the speed fraction the step was taken at (0: held)
  double distance_m = 0.0;        // robot-human distance after the step
};

// The robot measured against the human's mannequin: FCL distance on the cell's fixtures (the cubes are
// left out: they do not decide how close the human is).
class SeparationMonitor {
 public:
  // INVALID_ARGUMENT for bad options; the collision world's errors.
  static absl::StatusOr<SeparationMonitor> Create(const robot::RobotModel& robot, const model::Scene& scene,
                                                  const SeparationMonitorOptions& options);

  // The least distance between the robot at `q` and the human's capsules (+infinity beyond the range
  // monitored).
  double Distance(std::span<const double> q, std::span<const collision::HumanCapsule> human);
  // Advances `playback` from `progress_s` (the robot at `q`) by `dt` seconds scaled by the distance to
  // `human`; holds the robot instead when the step would bring it within the protective distance.
  MonitoredStep Step(const TrajectoryPlayback& playback, double progress_s, std::span<const double> q,
                     std::span<const collision::HumanCapsule> human, double dt);
  const SeparationMonitorOptions& options() const { return options_; }
  // The checker it measures with (the cell's fixtures), e.g. to hold the human's reach clear of the robot.
  collision::CollisionChecker& checker() { return checker_; }

 private:
  SeparationMonitor(collision::CollisionChecker checker, const SeparationMonitorOptions& options)
      : checker_(std::move(checker)), options_(options) {}
  collision::CollisionChecker checker_;
  SeparationMonitorOptions options_;
};

}  // namespace tandem::cell
