// The search beyond the small models of planner_bounds_test: the shipped mosaics proven optimal (the
// counting bound of two timelines), generated mosaics and multi-agent cells planned to a guaranteed plan
// within a node cap, and the generators' own promises (valid, deterministic). Node caps only: no result
// here depends on the machine's speed.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <set>
#include <string>

#include "core/model/process_validation.h"
#include "core/model/scene_validation.h"
#include "core/process/model_families.h"
#include "core/process/mosaic_model.h"
#include "core/process/plan_checker.h"
#include "core/process/process_planner.h"
#include "core/process/robot_durations.h"
#include "core/robot/inverse_kinematics.h"
#include "tests/common/shipped_scenes.h"

namespace tandem::process {
namespace {

using tandem::testing::ShippedScene;
using tandem::testing::SourcePath;

std::shared_ptr<const robot::InverseKinematics> Ik() {
  static const auto ik = [] {
    auto robot = robot::RobotModel::FromUrdfFile(SourcePath("data/robot/ur5_track.urdf"));
    if (!robot.ok()) throw std::runtime_error(std::string(robot.status().message()));
    return std::make_shared<const robot::InverseKinematics>(*robot);
  }();
  return ik;
}

// The model PlanProcess builds for a mosaic goal: robot durations from IK, human durations from reach.
model::ProcessModel ServerMosaicModel(const model::Scene& scene,
                                      const std::map<std::string, std::set<model::WorkerKind>>* allocation = nullptr) {
  MosaicModelOptions options;
  if (allocation) options.allocation = *allocation;
  options.robot_duration = RobotJointMotionDuration(Ik(), scene);
  options.human_duration = HumanReachDuration(scene.human);
  auto model = BuildMosaicModel(scene, options);
  if (!model.ok()) throw std::runtime_error(std::string(model.status().message()));
  return *model;
}

ProcessPlanningResult Plan(const model::ProcessModel& m, double stop_gap, std::int64_t node_cap) {
  Termination termination;
  termination.max_iterations = node_cap;
  ProcessPlanningOptions options;
  options.stop_gap = stop_gap;
  auto result = PlanProcess(m, options, termination);
  if (!result.ok()) throw std::runtime_error(std::string(result.status().message()));
  return *result;
}

TEST(SearchScale, TheShippedMosaicsAreProvenOptimal) {
  // Proofs within a few hundred nodes; the cap leaves room tenfold (mosaic-50 takes 242 today).
  for (const char* name : {"mosaic-4", "mosaic-9", "mosaic-16", "mosaic-50"}) {
    SCOPED_TRACE(name);
    const model::ProcessModel m = ServerMosaicModel(ShippedScene(name));
    const ProcessPlanningResult result = Plan(m, 0.0, 3000);
    EXPECT_TRUE(result.search_complete) << result.nodes_expanded << " nodes";
    EXPECT_NEAR(result.lower_bound_s, result.plan.makespan_s, 1e-6);
    EXPECT_TRUE(CheckPlan(m, result.plan).ok()) << CheckPlan(m, result.plan);
  }
}

TEST(SearchScale, GeneratedMosaicsAreValidAndPlannedWithinOnePercent) {
  const model::Scene base = ShippedScene("mosaic-50");
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const int slots = 16 + static_cast<int>((seed - 1) * 48 / 19);
    SCOPED_TRACE(slots);
    const GeneratedMosaic generated = GenerateMosaic(base, slots, seed);
    const model::Scene& scene = generated.scene;
    ASSERT_EQ(static_cast<int>(scene.slots.size()), slots);
    // Every part is valid, the labels unique, and no two parts on the table overlap.
    std::set<std::string> labels;
    for (const auto& slot : scene.slots) {
      EXPECT_TRUE(model::ValidateSlot(slot, "slot").ok()) << model::ValidateSlot(slot, "slot");
      EXPECT_TRUE(labels.insert(slot.label).second) << slot.label;
    }
    for (const auto& object : scene.objects) EXPECT_TRUE(model::ValidateObject(object, "object").ok());
    for (const auto& obstacle : scene.obstacles) EXPECT_TRUE(model::ValidateObstacle(obstacle, "obstacle").ok());
    struct Footprint {
      std::string what;
      double x, y, half;
    };
    std::vector<Footprint> parts;
    for (const auto& slot : scene.slots) parts.push_back({slot.label, slot.pose.position.x, slot.pose.position.y, 0.025});
    for (const auto& object : scene.objects) parts.push_back({object.id, object.pose.position.x, object.pose.position.y, 0.025});
    for (const auto& obstacle : scene.obstacles) {
      if (obstacle.id.rfind("post", 0) == 0) parts.push_back({obstacle.id, obstacle.pose.position.x, obstacle.pose.position.y, 0.03});
    }
    for (size_t i = 0; i < parts.size(); ++i) {
      for (size_t j = i + 1; j < parts.size(); ++j) {
        const double d = std::hypot(parts[i].x - parts[j].x, parts[i].y - parts[j].y);
        EXPECT_GT(d, parts[i].half + parts[j].half) << parts[i].what << " overlaps " << parts[j].what;
      }
    }
    // The same seed, the same mosaic.
    EXPECT_EQ(GenerateMosaic(base, slots, seed).scene, scene);
    const model::ProcessModel m = ServerMosaicModel(scene, &generated.allocation);
    ASSERT_EQ(static_cast<int>(m.tasks.size()), slots);
    const ProcessPlanningResult result = Plan(m, 0.01, 20000);
    EXPECT_LE(result.plan.makespan_s, result.lower_bound_s * 1.01 + 1e-9) << result.nodes_expanded << " nodes";
    EXPECT_TRUE(CheckPlan(m, result.plan).ok()) << CheckPlan(m, result.plan);
  }
}

TEST(SearchScale, MultiAgentCellsGetAGuaranteedPlanAndAnHonestBound) {
  for (const auto& [workers, tasks] : std::vector<std::pair<int, int>>{{2, 100}, {3, 100}, {3, 200}}) {
    SCOPED_TRACE(std::to_string(workers) + "x" + std::to_string(workers) + "-" + std::to_string(tasks));
    CellFamilyOptions cell;
    cell.robots = workers;
    cell.humans = workers;
    cell.tasks = tasks;
    const model::ProcessModel m = GenerateCellModel(cell);
    ASSERT_TRUE(model::ValidateProcessModel(m).ok()) << model::ValidateProcessModel(m);
    EXPECT_EQ(static_cast<int>(m.precedences.size()), tasks - cell.columns);
    // The first plan takes one node per task and one per placement; the cap allows a little search.
    const ProcessPlanningResult result = Plan(m, 0.05, 3 * tasks);
    EXPECT_TRUE(CheckPlan(m, result.plan).ok()) << CheckPlan(m, result.plan);
    EXPECT_LE(result.lower_bound_s, result.plan.makespan_s + 1e-9);
    // The bound is the weighted mean load at least: no worker can be busier on average than that.
    double least_total = 0.0;
    for (const auto& task : m.tasks) {
      double least = task.durations.front().nominal_s;
      for (const auto& d : task.durations) least = std::min(least, d.nominal_s);
      least_total += least;
    }
    EXPECT_GE(result.lower_bound_s, least_total / (2.0 * workers) - 1e-9);
    // Every worker gets work: the allocation spreads over all of them.
    for (const auto& timeline : result.plan.timelines) {
      if (!timeline.worker_id.empty()) {
        EXPECT_FALSE(timeline.tokens.empty()) << timeline.worker_id;
      }
    }
    EXPECT_EQ(GenerateCellModel(cell).tasks.size(), m.tasks.size());
  }
}

}  // namespace
}  // namespace tandem::process
