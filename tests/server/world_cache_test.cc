// The world cache at its grain: the allowed-collision matrix is sampled again only when a fixture moves,
// a world is rebuilt only when a fixture or a cube changes (not for the robot's joints or the human), the
// last few worlds are kept, and a cancelled build caches nothing.

#include "server/world_cache.h"

#include <gtest/gtest.h>

#include "tests/common/shipped_scenes.h"

namespace tandem::server {
namespace {

robot::RobotModel Robot() {
  auto robot = robot::RobotModel::FromUrdfFile(testing::SourcePath("data/robot/ur5_track.urdf"));
  if (!robot.ok()) throw std::runtime_error(std::string(robot.status().message()));
  return *robot;
}

TEST(WorldCache, TheMatrixFollowsTheFixturesAndTheWorldTheFixturesAndCubes) {
  const robot::RobotModel robot = Robot();
  WorldCache cache(robot, {2, 200});
  model::Scene scene = testing::ShippedScene("mosaic-9");
  scene.version = 1;
  const model::Object cube = scene.objects[0];
  const model::Obstacle table = scene.obstacles[0];
  auto first = cache.World(scene);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(cache.acm_samplings(), 1u);

  // The robot's joints and the human move: a new version, the same world.
  scene.version = 2;
  scene.robot.positions[1] += 0.3;
  scene.human.pose.position.x += 0.2;
  auto moved_people = cache.World(scene);
  ASSERT_TRUE(moved_people.ok());
  EXPECT_EQ(moved_people->get(), first->get());
  EXPECT_EQ(cache.acm_samplings(), 1u);
  EXPECT_EQ(cache.misses(), 1u);

  // A cube moves: a new world, on the same matrix.
  scene.version = 3;
  scene.objects[0].pose.position.x += 0.05;
  auto moved_cube = cache.World(scene);
  ASSERT_TRUE(moved_cube.ok());
  EXPECT_NE(moved_cube->get(), first->get());
  EXPECT_EQ(cache.acm_samplings(), 1u);
  EXPECT_EQ(cache.misses(), 2u);

  // Both worlds are kept (two of them): asking for the first again is a hit.
  scene.objects[0] = cube;
  auto again = cache.World(scene);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->get(), first->get());
  EXPECT_EQ(cache.misses(), 2u);

  // A fixture moves: the matrix is sampled again.
  scene.obstacles[0].pose.position.y += 0.01;
  auto moved_table = cache.World(scene);
  ASSERT_TRUE(moved_table.ok());
  EXPECT_EQ(cache.acm_samplings(), 2u);

  // Three worlds built, two kept: the oldest (the moved cube's) is gone, the newest two answer.
  EXPECT_EQ(cache.World(scene)->get(), moved_table->get());
  scene.obstacles[0] = table;
  EXPECT_EQ(cache.World(scene)->get(), first->get());
  const std::uint64_t misses = cache.misses();
  scene.objects[0].pose.position.x += 0.05;
  EXPECT_NE(cache.World(scene)->get(), moved_cube->get());
  EXPECT_EQ(cache.misses(), misses + 1);
}

TEST(WorldCache, ACancelledBuildIsRefusedAndCachesNothing) {
  const robot::RobotModel robot = Robot();
  WorldCache cache(robot, {4, 20000});
  const model::Scene scene = testing::ShippedScene("mosaic-9");
  Termination cancelled;
  cancelled.cancelled = [] { return true; };
  auto refused = cache.World(scene, cancelled);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kCancelled) << refused.status();
  Termination expired = Termination::After(0.0);
  EXPECT_EQ(cache.World(scene, expired).status().code(), absl::StatusCode::kDeadlineExceeded);
  WorldCache quick(robot, {4, 200});
  auto built = quick.World(scene);
  ASSERT_TRUE(built.ok()) << built.status();
  EXPECT_EQ(quick.World(scene)->get(), built->get());
  EXPECT_EQ(quick.hits(), 1u);
}

}  // namespace
}  // namespace tandem::server
