#include "core/process/robot_durations.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include "core/model/eigen_pose.h"
#include "core/robot/tool_pose.h"

namespace tandem::process {
namespace {

// The time of a straight joint-space move: its slowest joint at full speed.
double MoveTime(const std::vector<robot::Joint>& joints, const std::vector<double>& from, const std::vector<double>& to) {
  double time = 0.0;
  for (size_t j = 0; j < joints.size(); ++j) time = std::max(time, std::abs(to[j] - from[j]) / joints[j].limits.velocity);
  return time;
}

// The IK solution of `pose` that the robot reaches fastest from `from`; nullopt when out of reach.
std::optional<std::vector<double>> NearestSolution(const robot::InverseKinematics& ik, const Eigen::Isometry3d& pose,
                                                   const std::vector<double>& from, double track_resolution) {
  robot::IkOptions options;
  options.seed = from;
  options.turn_copies = robot::TurnCopies::kNearest;
  options.track_resolution = track_resolution;
  auto result = ik.Solve(pose, options);
  if (!result.ok() || result->solutions.empty()) return std::nullopt;
  const auto& joints = ik.kinematics().joints();
  const std::vector<double>* best = nullptr;
  double best_time = std::numeric_limits<double>::infinity();
  for (const auto& solution : result->solutions) {
    const double time = MoveTime(joints, from, solution);
    if (time < best_time) {
      best_time = time;
      best = &solution;
    }
  }
  return *best;
}

// The scene's stored configuration in the model's joint order; joints it does not name stay at the
// middle of their range (0 for a +-2 pi joint).
std::vector<double> HomeConfiguration(const robot::InverseKinematics& ik, const model::Scene& scene) {
  const auto& joints = ik.kinematics().joints();
  std::vector<double> home(joints.size(), 0.0);
  for (size_t j = 0; j < joints.size(); ++j) {
    if (std::isfinite(joints[j].limits.lower) && std::isfinite(joints[j].limits.upper)) {
      home[j] = 0.5 * (joints[j].limits.lower + joints[j].limits.upper);
    }
    for (size_t i = 0; i < scene.robot.joint_names.size(); ++i) {
      if (scene.robot.joint_names[i] == joints[j].name) home[j] = scene.robot.positions[i];
    }
  }
  robot::ClampToLimits(joints, home);
  return home;
}

}  // namespace

PickPlaceDuration RobotJointMotionDuration(const std::shared_ptr<const robot::InverseKinematics>& ik,
                                           const model::Scene& scene, const RobotMotionTiming& timing) {
  const Eigen::Isometry3d base_inverse = model::ToIsometry(scene.robot_base).inverse();
  const std::vector<double> home = HomeConfiguration(*ik, scene);
  return [ik, base_inverse, home, timing](const model::Object& cube, const model::Slot& slot) {
    const auto& joints = ik->kinematics().joints();
    const double linear = 2.0 * timing.approach_m / timing.approach_speed;  // down and up again
    double total = 2.0 * timing.gripper_s + 2.0 * linear;
    std::vector<double> at = home;
    for (const model::Vector3& point : {cube.pose.position, slot.pose.position}) {
      const model::Vector3 above{point.x, point.y, point.z + timing.approach_m};
      auto approach = NearestSolution(*ik, base_inverse * robot::TopDownToolPose({above.x, above.y, above.z}), at, timing.track_resolution_m);
      if (!approach) return std::numeric_limits<double>::infinity();
      total += MoveTime(joints, at, *approach);
      at = *approach;
    }
    return total + MoveTime(joints, at, home);
  };
}

}  // namespace tandem::process
