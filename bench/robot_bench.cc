// robot: the costs the motion planner pays per query on the cell's robot (UR5 on its track, 7 joints):
// forward kinematics of the tool, analytic arm IK (all solutions), IK of the 7-joint robot on a track
// grid, one full-robot collision check in the 50-cube scene, one distance query, and the world after a cube
// was placed, built again and derived. Targets: FK < 1 us, arm IK < 5 us, collision < 20 us (medians).

#include <benchmark/benchmark.h>

#include <fstream>
#include <random>
#include <sstream>

#include "core/collision/allowed_collision_sampling.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_world.h"
#include "core/model/eigen_pose.h"
#include "core/robot/tool_pose.h"
#include "core/robot/inverse_kinematics.h"
#include "core/robot/ur_ik.h"
#include "proto/convert/json_files.h"

namespace {

using namespace tandem;

struct Cell {
  Cell() {
    robot = std::make_unique<robot::RobotModel>(*robot::RobotModel::FromUrdfFile(std::string(TANDEM_DATA_DIR) + "/robot/ur5_track.urdf"));
    ik = std::make_unique<robot::InverseKinematics>(*robot);
    ur = std::make_unique<robot::UrIk>(*robot::UrIk::Create(*robot));
    auto loaded = convert::ReadSceneFile(std::string(TANDEM_DATA_DIR) + "/scenes/mosaic-50.json");
    if (!loaded.ok()) std::abort();
    scene = *std::move(loaded);
    world = *collision::CollisionWorld::Create(*robot, scene, *collision::ComputeAllowedCollisionMatrix(*robot, scene));
    // Collision-free configurations spread over the workspace: IK solutions above the cubes.
    const Eigen::Isometry3d base = model::ToIsometry(scene.robot_base);
    collision::CollisionChecker checker(world);
    for (const auto& cube : scene.objects) {
      const model::Vector3 above{cube.pose.position.x, cube.pose.position.y, cube.pose.position.z + 0.1};
      auto solved = ik->Solve(base.inverse() * robot::TopDownToolPose({above.x, above.y, above.z}));
      for (const auto& q : solved->solutions) {
        if (checker.IsValid(q)) {
          configurations.push_back(q);
          break;
        }
      }
    }
  }
  std::unique_ptr<robot::RobotModel> robot;
  std::unique_ptr<robot::InverseKinematics> ik;
  std::unique_ptr<robot::UrIk> ur;
  model::Scene scene;
  std::shared_ptr<const collision::CollisionWorld> world;
  std::vector<std::vector<double>> configurations;
};

Cell& TheCell() {
  static Cell cell;
  return cell;
}

void BM_fk(benchmark::State& state) {
  Cell& cell = TheCell();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(cell.ik->kinematics().TipPose(cell.configurations[i++ % cell.configurations.size()]));
  }
}
BENCHMARK(BM_fk)->Unit(benchmark::kMicrosecond);

void BM_ik_arm(benchmark::State& state) {
  Cell& cell = TheCell();
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& q : cell.configurations) {
    robot::UrJointVector arm;
    std::copy(q.begin() + 1, q.end(), arm.begin());
    poses.push_back(cell.ur->Forward(arm));
  }
  robot::UrIkOptions options;
  options.turn_copies = robot::TurnCopies::kNearest;  // the up to 8 postures, one copy each
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(cell.ur->Solve(poses[i++ % poses.size()], options));
}
BENCHMARK(BM_ik_arm)->Unit(benchmark::kMicrosecond);

void BM_ik_track(benchmark::State& state) {
  Cell& cell = TheCell();
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& q : cell.configurations) poses.push_back(cell.ik->kinematics().TipPose(q));
  robot::IkOptions options;
  options.turn_copies = robot::TurnCopies::kNearest;
  options.track_resolution = 0.05;  // 31 track positions
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(cell.ik->Solve(poses[i++ % poses.size()], options));
}
BENCHMARK(BM_ik_track)->Unit(benchmark::kMicrosecond);

void BM_collision(benchmark::State& state) {
  Cell& cell = TheCell();
  collision::CollisionChecker checker(cell.world);
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(checker.IsValid(cell.configurations[i++ % cell.configurations.size()]));
}
BENCHMARK(BM_collision)->Unit(benchmark::kMicrosecond);

void BM_distance(benchmark::State& state) {
  Cell& cell = TheCell();
  collision::CollisionChecker checker(cell.world);
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(checker.Distance(cell.configurations[i++ % cell.configurations.size()]));
}
BENCHMARK(BM_distance)->Unit(benchmark::kMicrosecond);

// The world after the robot released a cube in a slot: built again from the scene with the cube moved
// (what PlanAction did) against derived from the current world (CollisionWorld::WithObjectAt).
void BM_world_rebuilt_with_a_cube_placed(benchmark::State& state) {
  Cell& cell = TheCell();
  model::Scene placed = cell.scene;
  model::PlaceObjectInSlot(placed, placed.objects.front().id, placed.slots.front().label);
  for (auto _ : state) benchmark::DoNotOptimize(collision::CollisionWorld::Create(*cell.robot, placed, cell.world->acm()));
}
BENCHMARK(BM_world_rebuilt_with_a_cube_placed)->Unit(benchmark::kMicrosecond);

void BM_world_derived_with_a_cube_placed(benchmark::State& state) {
  Cell& cell = TheCell();
  const std::string& cube = cell.scene.objects.front().id;
  const model::Pose& slot = cell.scene.slots.front().pose;
  for (auto _ : state) benchmark::DoNotOptimize(cell.world->WithObjectAt(cube, slot));
}
BENCHMARK(BM_world_derived_with_a_cube_placed)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
