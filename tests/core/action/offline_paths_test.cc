// The pre-computed baseline: its path store (bounded, least recently used first), its offline phase (every
// path a mosaic can need, planned once, resumable) and its online replay (hits, misses where no key point
// is, fallbacks where the world changed).

#include "core/action/offline_paths.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "core/action/action_planner.h"
#include "core/collision/collision_world.h"
#include "core/model/eigen_pose.h"
#include "core/robot/kinematics.h"
#include "tests/core/action/planning_fixtures.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action {
namespace {

using ::testing::HasSubstr;
using collision::testing::Robot;
using testing::WorldOf;

Termination Capped() { return testing::Capped(2000); }

std::vector<double> Home() { return collision::testing::kHome; }

OfflinePhaseOptions Offline() {
  OfflinePhaseOptions options;
  options.movement_budget_s = 60.0;
  options.safety = ActionPlanningOptions{}.safety;
  return options;
}

ActionPlanningOptions Precomputed(PathCache& cache) {
  ActionPlanningOptions options;
  options.strategy = ActionStrategy::kPrecomputed;
  options.movement_budget_s = 60.0;
  options.goals.turn_copies = robot::TurnCopies::kNearest;
  options.path_cache = &cache;
  return options;
}

motion::MovementResult Straight(const std::vector<double>& from, const std::vector<double>& to) {
  motion::MovementResult path;
  path.status = motion::MovementStatus::kExactSolution;
  path.waypoints = {from, to};
  return path;
}

TEST(PathCache, KeepsItsBoundDroppingTheLeastRecentlyUsed) {
  PathCache cache(WorldOf(collision::testing::Cell()), 4);
  std::vector<PathQuery> queries;
  for (int i = 0; i < 6; ++i) {
    std::vector<double> to = Home();
    to[0] = 0.1 * (i + 1);
    PathQuery query;
    query.from = Home();
    query.to = to;
    queries.push_back(query);
  }
  for (int i = 0; i < 4; ++i) cache.Store(queries[i], Straight(queries[i].from, queries[i].to));
  ASSERT_TRUE(cache.Find(queries[0]).has_value());  // now the most recently used
  cache.Store(queries[4], Straight(queries[4].from, queries[4].to));
  cache.Store(queries[5], Straight(queries[5].from, queries[5].to));
  const PathCacheStatistics statistics = cache.statistics();
  EXPECT_EQ(statistics.paths, 4);
  EXPECT_EQ(statistics.evictions, 2);
  EXPECT_TRUE(cache.Contains(queries[0]));
  EXPECT_FALSE(cache.Contains(queries[1]));
  EXPECT_FALSE(cache.Contains(queries[2]));
  EXPECT_TRUE(cache.Contains(queries[3]));
  EXPECT_FALSE(cache.Find(queries[1]).has_value());
  EXPECT_EQ(cache.statistics().misses, 1);
  EXPECT_EQ(cache.statistics().hits, 1);
  // What the gripper holds is part of a path's identity; the lists of what it may touch are not.
  PathQuery carrying = queries[0];
  carrying.carried = collision::AttachedObject{"cube", model::Box{{0.05, 0.05, 0.05}}, "", Eigen::Isometry3d::Identity()};
  carrying.carried_grasp = 0;
  EXPECT_FALSE(cache.Contains(carrying));
  PathQuery listed = queries[0];
  listed.margin_exempt = {"table"};
  EXPECT_TRUE(cache.Contains(listed));
}

// mosaic-4: four cubes, four slots. Its offline phase stores every path the mosaic can need.
TEST(OfflinePhase, StoresEveryPathTheMosaicCanNeedOnceAndGoesOnWhereItStopped) {
  const model::Scene scene = tandem::testing::ShippedScene("mosaic-4");
  const robot::InverseKinematics ik(Robot());
  PathCache cache(WorldOf(scene));
  // Stopped once it stored five paths, it keeps them.
  Termination stopped = Capped();
  stopped.cancelled = [&cache] { return cache.statistics().paths >= 5; };
  auto partial = PrecomputePaths(cache, scene, ik, PickAndPlace(), Home(), Offline(), stopped);
  ASSERT_EQ(partial.status().code(), absl::StatusCode::kCancelled) << partial.status();
  EXPECT_THAT(partial.status().message(), HasSubstr("paths"));
  EXPECT_FALSE(cache.complete());
  const int64_t stored_before = cache.statistics().paths;
  EXPECT_EQ(stored_before, 5);

  auto report = PrecomputePaths(cache, scene, ik, PickAndPlace(), Home(), Offline(), Capped());
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_TRUE(cache.complete());
  // Each cube fits the slots of its colour (blue: two, orange and white: one each). Per cube: home ->
  // approach, approach -> grasp -> retreat and retreat -> each slot it fits; per (slot, grasp) point:
  // approach -> place -> retreat, retreat -> every cube's approach, retreat -> home.
  EXPECT_EQ(report->cubes, 4);
  ASSERT_GE(report->slot_points, 4);
  int fits = 0;
  for (const model::Object& cube : scene.objects) {
    for (const model::Slot& slot : scene.slots) fits += model::HasAllTags(cube.tags, slot.required_tags);
  }
  EXPECT_GE(report->paths, 4 * 3 + fits + report->slot_points * (2 + 4 + 1));
  EXPECT_EQ(report->planned + stored_before, report->paths) << "each path planned once";
  EXPECT_EQ(report->failures, 0);
  EXPECT_EQ(cache.statistics().paths, report->paths);
  EXPECT_EQ(cache.statistics().offline_paths, report->paths);  // the stopped call counted its own
  EXPECT_GT(report->time_s, 0.0);

  // Once complete it returns at once.
  auto again = PrecomputePaths(cache, scene, ik, PickAndPlace(), Home(), Offline(), Capped());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->planned, 0);
  EXPECT_EQ(again->paths, 0);
}

TEST(OfflinePhase, OnlineItReplaysHitsFromKeyPointsAndPlansMissesAndWhatChangedOnline) {
  const model::Scene scene = tandem::testing::ShippedScene("mosaic-4");
  const robot::InverseKinematics ik(Robot());
  const auto world = WorldOf(scene);
  PathCache cache(world);
  ASSERT_TRUE(PrecomputePaths(cache, scene, ik, PickAndPlace(), Home(), Offline(), Capped()).ok());
  ObjectSelector blue;
  blue.tags = {{"color", "blue"}};

  // From home, as set up: every movement replays a stored path.
  auto replayed = PlanAction(scene, world, ik, PickAndPlace(), blue, "A1", Home(), Precomputed(cache), Capped());
  ASSERT_TRUE(replayed.ok()) << replayed.status();
  for (const PlannedMovement& m : replayed->movements) {
    if (!m.trajectory.samples.empty()) {
      EXPECT_EQ(m.source, PathSource::kCacheHit) << m.name;
    }
  }
  EXPECT_GT(replayed->cost_rad, 0.0);

  // From somewhere that is no key point the first movement has nothing stored: planned online; the rest
  // continue from key points.
  std::vector<double> elsewhere = Home();
  elsewhere[0] = 0.2;
  auto from_elsewhere = PlanAction(scene, world, ik, PickAndPlace(), blue, "A1", elsewhere, Precomputed(cache), Capped());
  ASSERT_TRUE(from_elsewhere.ok()) << from_elsewhere.status();
  EXPECT_EQ(from_elsewhere->movements[0].source, PathSource::kCacheMiss);
  EXPECT_EQ(from_elsewhere->movements[2].source, PathSource::kCacheHit);

  // Something the offline phase never saw: a post where the stored approach has its tool half way. The
  // replay collides, so that movement is planned online; the rest replay.
  const auto& approach = replayed->movements[0].trajectory.samples;
  const std::vector<double>& middle = approach[approach.size() / 2].positions;
  const Eigen::Vector3d in_the_way = (world->robot_base() * robot::Kinematics(Robot()).TipPose(middle)).translation();
  model::Scene changed = scene;
  changed.obstacles.push_back({"post", model::Box{{0.04, 0.04, 0.04}}, {{in_the_way.x(), in_the_way.y(), in_the_way.z()}, {}}});
  const int64_t fallbacks = cache.statistics().fallbacks;
  auto around = PlanAction(changed, WorldOf(changed), ik, PickAndPlace(), blue, "A1", Home(), Precomputed(cache), Capped());
  ASSERT_TRUE(around.ok()) << around.status();
  EXPECT_EQ(around->movements[0].source, PathSource::kCacheFallback);
  EXPECT_EQ(around->movements[2].source, PathSource::kCacheHit);
  EXPECT_EQ(cache.statistics().fallbacks, fallbacks + 1);
  EXPECT_EQ(around->object_id, replayed->object_id);
}

}  // namespace
}  // namespace tandem::action
