// The paper's single-goal baseline (ActionStrategy::kSingleGoal) against the joint-space nearest goal and
// multi-goal, on scenes built for the case: two blue cubes in the two-sided cell, nothing else to take.

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/action/action_planner.h"
#include "core/action/pick_and_place.h"
#include "core/model/eigen_pose.h"
#include "core/robot/kinematics.h"
#include "tests/common/shipped_scenes.h"
#include "tests/core/action/planning_fixtures.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action {
namespace {

using collision::testing::Robot;
using testing::Capped;
using testing::Options;
using testing::WorldOf;

constexpr char kNear[] = "cube-blue-near";
constexpr char kFar[] = "cube-blue-far";
constexpr char kSlot[] = "E3";

struct TwoCubeCell {
  model::Scene scene;
  std::shared_ptr<const collision::CollisionWorld> world;
  robot::InverseKinematics ik{Robot()};
};

// The two-sided cell's tables without its bins, two blue cubes only, at `near` and `far` (x, y on a table,
// yaw 0), and `extra` obstacles.
TwoCubeCell TwoBlueCubes(const Eigen::Vector2d& near, const Eigen::Vector2d& far,
                         const std::vector<model::Obstacle>& extra = {}) {
  TwoCubeCell cell;
  cell.scene = tandem::testing::ShippedScene("mosaic-50-two-sided");
  std::erase_if(cell.scene.obstacles, [](const model::Obstacle& o) { return o.id.starts_with("bin-"); });
  model::Object blue;
  for (const model::Object& object : cell.scene.objects) {
    if (object.tags.at("color") == "blue") blue = object;
  }
  cell.scene.objects.clear();
  for (const auto& [id, xy] : {std::pair{kNear, near}, std::pair{kFar, far}}) {
    model::Object cube = blue;
    cube.id = id;
    cube.pose.position.x = xy.x();
    cube.pose.position.y = xy.y();
    cell.scene.objects.push_back(cube);
  }
  cell.scene.obstacles.insert(cell.scene.obstacles.end(), extra.begin(), extra.end());
  cell.world = WorldOf(cell.scene);
  return cell;
}

ObjectSelector Blue() {
  ObjectSelector selector;
  selector.tags = {{"color", "blue"}};
  return selector;
}

// The tool's position in the cell frame at `q`.
Eigen::Vector3d ToolAt(const TwoCubeCell& cell, const std::vector<double>& q) {
  return cell.world->robot_base() * robot::Kinematics(Robot()).TipPose(q).translation();
}

double DistanceFromTool(const TwoCubeCell& cell, const std::vector<double>& q, const std::string& id) {
  return (model::ToIsometry(model::FindObject(cell.scene, id)->pose).translation() - ToolAt(cell, q)).norm();
}

// Where the robot stands after placing a cube into E3 (the last configuration of a pick-and-place into it):
// the tool 10 cm above the slot, the arm over the front table.
const std::vector<double> kAboveE3 = {0.35,
                                      -1.1302066002423965,
                                      -1.0868721780265087,
                                      1.4465432339572757,
                                      -1.9304673827256629,
                                      -1.5707963267948966,
                                      0.44058972655249989};

// A cube on the rear table, just behind the track: nearer the tool above E3 than the far one, but the arm
// must turn over backwards to reach it. The far cube lies on the front table 0.85 m along the track: a slide
// and a short reach.
const Eigen::Vector2d kBehindTheTrack{-0.03, -0.22};
const Eigen::Vector2d kAlongTheTrack{0.82, 0.55};

absl::StatusOr<ActionPlan> PlanFrom(const TwoCubeCell& cell, const std::vector<double>& start, ActionStrategy strategy,
                                    std::uint64_t seed = 1) {
  return PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), kSlot, start, Options(strategy, seed),
                    Capped());
}

TEST(SingleGoal, TakesTheCubeNearestTheToolEvenWhenAnotherIsNearerInJointSpace) {
  const TwoCubeCell cell = TwoBlueCubes(kBehindTheTrack, kAlongTheTrack);
  ASSERT_LT(DistanceFromTool(cell, kAboveE3, kNear), DistanceFromTool(cell, kAboveE3, kFar));
  auto joint_nearest = PlanFrom(cell, kAboveE3, ActionStrategy::kJointNearestGoal);
  ASSERT_TRUE(joint_nearest.ok()) << joint_nearest.status();
  ASSERT_EQ(joint_nearest->object_id, kFar) << "the scene must hold a cube nearer in joint space than the nearest";

  auto single = PlanFrom(cell, kAboveE3, ActionStrategy::kSingleGoal);
  ASSERT_TRUE(single.ok()) << single.status();
  EXPECT_EQ(single->object_id, kNear);
  testing::ExpectValidPickAndPlace(cell.scene, cell.world, *single, kAboveE3, kSlot, {}, {{"color", "blue"}});
  // Reaching behind the track costs more than the slide: the choice of goal matters here.
  EXPECT_GT(single->cost_rad, joint_nearest->cost_rad);
}

TEST(SingleGoal, MultiGoalIsNeverWorseWhenTheNearestCubeIsWalledOff) {
  // A 30 cm wall between the track and the cube behind it: the arm must reach over it.
  model::Obstacle wall;
  wall.id = "wall";
  wall.shape = model::Box{{0.3, 0.01, 0.3}};
  wall.pose.position = {kBehindTheTrack.x(), -0.17, 0.75 + 0.15};
  const Eigen::Vector2d walled_off = kBehindTheTrack + Eigen::Vector2d(0, -0.04);
  const TwoCubeCell cell = TwoBlueCubes(walled_off, kAlongTheTrack, {wall});
  const TwoCubeCell open = TwoBlueCubes(walled_off, kAlongTheTrack);
  ASSERT_LT(DistanceFromTool(cell, kAboveE3, kNear), DistanceFromTool(cell, kAboveE3, kFar));
  for (const std::uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(seed);
    auto single = PlanFrom(cell, kAboveE3, ActionStrategy::kSingleGoal, seed);
    auto multi = PlanFrom(cell, kAboveE3, ActionStrategy::kMultiGoal, seed);
    auto unwalled = PlanFrom(open, kAboveE3, ActionStrategy::kSingleGoal, seed);
    ASSERT_TRUE(single.ok()) << single.status();
    ASSERT_TRUE(multi.ok()) << multi.status();
    ASSERT_TRUE(unwalled.ok()) << unwalled.status();
    ASSERT_EQ(single->object_id, kNear);
    ASSERT_EQ(unwalled->object_id, kNear);
    EXPECT_GT(single->movements.front().cost_rad, unwalled->movements.front().cost_rad)
        << "the wall must lengthen the way to the nearest cube";
    testing::ExpectValidPickAndPlace(cell.scene, cell.world, *single, kAboveE3, kSlot, {}, {{"color", "blue"}});
    testing::ExpectValidPickAndPlace(cell.scene, cell.world, *multi, kAboveE3, kSlot, {}, {{"color", "blue"}});
    EXPECT_LE(multi->cost_rad, single->cost_rad) << multi->object_id;
  }
}

}  // namespace
}  // namespace tandem::action
