#pragma once
// Speed-and-separation monitoring (ISO/TS 15066 style) as the cell's robot applies it: its speed a function
// of its least distance to the human (model::SeparationMonitoring, the scene's). The simulated robot and the
// planner's duration estimates both step a trajectory through this one monitor.

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/cell/trajectory_playback.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_types.h"
#include "core/model/scene.h"
#include "core/robot/robot_model.h"

namespace tandem::cell {

// The fraction of its planned speed the robot may move at, in [0, 1], at `distance_m` from the human
// (+infinity: nobody near).
double SpeedScale(const model::SeparationMonitoring& options, double distance_m);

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
  // INVALID_ARGUMENT naming the field for bad options (model::ValidateSeparationMonitoring); the collision
  // world's errors.
  static absl::StatusOr<SeparationMonitor> Create(const robot::RobotModel& robot, const model::Scene& scene,
                                                  const model::SeparationMonitoring& options);

  // The least distance between the robot at `q` and the human's capsules (+infinity beyond the range
  // monitored).
  double Distance(std::span<const double> q, std::span<const collision::HumanCapsule> human);
  // Advances `playback` from `progress_s` (the robot at `q`) by `dt` seconds scaled by the distance to
  // `human`; holds the robot instead when the step would bring it within the protective distance.
  MonitoredStep Step(const TrajectoryPlayback& playback, double progress_s, std::span<const double> q,
                     std::span<const collision::HumanCapsule> human, double dt);
  const model::SeparationMonitoring& options() const { return options_; }
  // The checker it measures with (the cell's fixtures), e.g. to hold the human's reach clear of the robot.
  collision::CollisionChecker& checker() { return checker_; }

 private:
  SeparationMonitor(collision::CollisionChecker checker, const model::SeparationMonitoring& options)
      : checker_(std::move(checker)), options_(options) {}
  collision::CollisionChecker checker_;
  model::SeparationMonitoring options_;
};

}  // namespace tandem::cell
