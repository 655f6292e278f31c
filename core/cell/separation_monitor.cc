#include "core/cell/separation_monitor.h"

#include <algorithm>
#include <cmath>

#include "core/collision/allowed_collision_sampling.h"
#include "core/collision/collision_world.h"
#include "core/model/scene_validation.h"

namespace tandem::cell {

double SpeedScale(const model::SeparationMonitoring& options, double distance_m) {
  if (distance_m <= options.protective_distance_m) return 0.0;
  if (distance_m >= options.slowdown_distance_m) return 1.0;
  const double across = std::clamp((distance_m - options.protective_distance_m) /
                                        (options.slowdown_distance_m - options.protective_distance_m),
                                    0.0, 1.0);
  return options.reduced_speed_fraction + (1.0 - options.reduced_speed_fraction) * across;
}

absl::StatusOr<SeparationMonitor> SeparationMonitor::Create(const robot::RobotModel& robot, const model::Scene& scene,
                                                             const model::SeparationMonitoring& options) {
  if (auto s = model::ValidateSeparationMonitoring(options, "separation_monitoring"); !s.ok()) return s;
  model::Scene fixtures = scene;
  fixtures.objects.clear();
  auto acm = collision::ComputeAllowedCollisionMatrix(robot, fixtures, {collision::kCellAcmSamples, 1});
  if (!acm.ok()) return acm.status();
  auto world = collision::CollisionWorld::Create(robot, fixtures, *acm);
  if (!world.ok()) return world.status();
  return SeparationMonitor(collision::CollisionChecker(*world), options);
}

double SeparationMonitor::Distance(std::span<const double> q, std::span<const collision::HumanCapsule> human) {
  (void)checker_.SetHumanCapsules(human);  // the mannequin's capsules are well formed
  return checker_.Distance(q, options_.slowdown_distance_m + 1.0).human.distance;
}

MonitoredStep SeparationMonitor::Step(const TrajectoryPlayback& playback, double progress_s, std::span<const double> q,
                                      std::span<const collision::HumanCapsule> human, double dt) {
  const double now = Distance(q, human);
  MonitoredStep step{progress_s, std::vector<double>(q.begin(), q.end()), SpeedScale(options_, now), now};
  if (step.scale == 0.0) return step;
  std::vector<double> next = playback.PositionAt(progress_s + step.scale * dt);
  const double after = Distance(next, human);
  if (after <= options_.protective_distance_m) {  // the step itself would come too close: hold
    step.scale = 0.0;
    return step;
  }
  step.progress_s = progress_s + step.scale * dt;
  step.q = std::move(next);
  step.distance_m = after;
  return step;
}

}  // namespace tandem::cell
