// ToolPath: where the tool centre point goes along an action's trajectories, in the cell frame.

#include <gtest/gtest.h>

#include <cmath>

#include "core/action/tool_path.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action {
namespace {

// A movement whose trajectory moves joint `joint` from `from` to `to` in `steps` samples, the rest at `q`.
PlannedMovement Sweep(std::vector<double> q, int joint, double from, double to, int steps) {
  PlannedMovement movement;
  movement.name = "sweep";
  for (int i = 0; i <= steps; ++i) {
    q[joint] = from + (to - from) * i / steps;
    movement.trajectory.samples.push_back({q, std::vector<double>(q.size(), 0.0), 0.01 * i});
  }
  return movement;
}

TEST(ToolPath, FollowsTheTrajectoriesInTheCellFrameWithPointsSpacedAndCapped) {
  const robot::RobotModel& model = collision::testing::Robot();
  const robot::Kinematics kinematics(model);
  const std::vector<double> q(static_cast<size_t>(kinematics.num_joints()), 0.3);
  ActionPlan plan;
  plan.movements.push_back(Sweep(q, 1, -1.0, 1.0, 400));  // the arm's base pan: an arc
  PlannedMovement gripper;  // no trajectory: adds nothing
  gripper.name = "close_gripper";
  plan.movements.push_back(gripper);
  plan.movements.push_back(Sweep(plan.movements[0].trajectory.samples.back().positions, 2, 0.3, -0.3, 200));
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(0.5, -0.2, 0.75);

  const std::vector<Eigen::Vector3d> path = ToolPath(kinematics, base, plan, {.spacing_m = 0.02, .max_points = 256});
  ASSERT_GE(path.size(), 10u);
  EXPECT_LE(path.size(), 256u);
  // A Vector3d, not the translation() block of the temporary pose, which would dangle.
  const auto tool_at = [&](const std::vector<double>& at) -> Eigen::Vector3d {
    return (base * kinematics.TipPose(at)).translation();
  };
  EXPECT_LT((path.front() - tool_at(plan.movements[0].trajectory.samples.front().positions)).norm(), 1e-12);
  EXPECT_LT((path.back() - tool_at(plan.movements[2].trajectory.samples.back().positions)).norm(), 1e-12);
  for (size_t i = 1; i + 1 < path.size(); ++i) EXPECT_GE((path[i] - path[i - 1]).norm(), 0.02 - 1e-12) << i;

  // A cap below the points the spacing gives: the spacing grows, the ends stay.
  const std::vector<Eigen::Vector3d> capped = ToolPath(kinematics, base, plan, {.spacing_m = 0.001, .max_points = 16});
  EXPECT_LE(capped.size(), 16u);
  EXPECT_EQ(capped.front(), path.front());
  EXPECT_EQ(capped.back(), path.back());

  EXPECT_TRUE(ToolPath(kinematics, base, ActionPlan{}).empty());
}

}  // namespace
}  // namespace tandem::action
