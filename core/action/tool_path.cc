#include "core/action/tool_path.h"

#include <algorithm>

namespace tandem::action {
namespace {

// Keeps the points at least `spacing` apart, the first and the last always.
std::vector<Eigen::Vector3d> Thinned(const std::vector<Eigen::Vector3d>& points, double spacing) {
  std::vector<Eigen::Vector3d> kept;
  for (const Eigen::Vector3d& point : points) {
    if (kept.empty() || (point - kept.back()).norm() >= spacing) kept.push_back(point);
  }
  if (!points.empty() && kept.back() != points.back()) kept.push_back(points.back());
  return kept;
}

}  // namespace

std::vector<Eigen::Vector3d> ToolPath(const robot::Kinematics& kinematics, const Eigen::Isometry3d& base,
                                      const ActionPlan& plan, const ToolPathOptions& options) {
  std::vector<Eigen::Vector3d> every;
  for (const PlannedMovement& movement : plan.movements) {
    for (const motion::TrajectorySample& sample : movement.trajectory.samples) {
      if (static_cast<int>(sample.positions.size()) != kinematics.num_joints()) continue;
      every.push_back(base * kinematics.TipPose(sample.positions).translation());
    }
  }
  double spacing = std::max(options.spacing_m, 1e-6);
  std::vector<Eigen::Vector3d> path = Thinned(every, spacing);
  while (path.size() > std::max<std::size_t>(options.max_points, 2)) {
    spacing *= 1.5;
    path = Thinned(every, spacing);
  }
  return path;
}

}  // namespace tandem::action
