// The clearance a pick-and-place keeps, measured on its returned trajectories by exact distance queries at
// a tenth of the planner's check step, in the cluttered cell (posts and a low bar between the supply and the
// mosaic) with the human reaching; the cluttered scene's validity; exact repetition of a seeded,
// iteration-capped plan; and the feasibility search that ends a movement's attempts.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/action/action_planner.h"
#include "core/action/human_posture.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_world.h"
#include "core/model/eigen_pose.h"
#include "core/model/scene_validation.h"
#include "core/robot/kinematics.h"
#include "tests/core/action/planning_fixtures.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action {
namespace {

using collision::testing::Robot;
using testing::Capped;
using testing::HumanReachingFor;
using testing::Options;
using testing::SlotOf;
using testing::WorldOf;

const model::Scene& Cluttered() {
  static const model::Scene* scene = new model::Scene(tandem::testing::ShippedScene("mosaic-50-cluttered"));
  return *scene;
}

// `scene` without the obstacles and objects named in `ids`.
model::Scene Without(model::Scene scene, const std::vector<std::string>& ids) {
  const std::set<std::string> gone(ids.begin(), ids.end());
  std::erase_if(scene.obstacles, [&](const model::Obstacle& o) { return gone.count(o.id) > 0; });
  std::erase_if(scene.objects, [&](const model::Object& o) { return gone.count(o.id) > 0; });
  return scene;
}

// The least distance of the robot and the cube it carries from the scene's obstacles and objects and from
// the human, along every trajectory of `plan`: each chord between two samples is cut into steps of at most
// 0.5 mrad per joint. Where the robot reaches down to the pick or the place, the table and the cubes
// around it are left out (ContactEntities): there the gripper must come closer than any margin.
double LeastClearance(const model::Scene& scene, const ActionPlan& plan, const std::string& slot_label,
                      const std::vector<collision::HumanCapsule>& human) {
  const auto object = std::find_if(scene.objects.begin(), scene.objects.end(),
                                   [&](const model::Object& o) { return o.id == plan.object_id; });
  if (object == scene.objects.end()) throw std::runtime_error("unknown object " + plan.object_id);
  const model::Slot& slot = SlotOf(scene, slot_label);
  model::Scene placed = scene;
  for (model::Object& o : placed.objects) {
    if (o.id == object->id) o.pose = slot.pose;
  }
  const robot::Kinematics kinematics(Robot());
  std::optional<collision::AttachedObject> carried;
  bool released = false;
  std::vector<double> previous;
  double least = std::numeric_limits<double>::infinity();
  for (const PlannedMovement& movement : plan.movements) {
    if (movement.name == "close_gripper") {
      const Eigen::Isometry3d tool = WorldOf(scene)->robot_base() * kinematics.TipPose(previous);
      carried = collision::AttachedObject{object->id, model::Box{object->size}, "", tool.inverse() * model::ToIsometry(object->pose)};
    }
    if (movement.name == "open_gripper" && carried) {
      carried.reset();
      released = true;
    }
    previous = movement.goal;
    if (movement.trajectory.samples.empty()) continue;
    // A copy, not a pointer into the loop's temporary PickAndPlace(), which is gone after the loop.
    std::optional<Movement> kind;
    for (const Movement& m : PickAndPlace().movements) {
      if (m.name == movement.name && m.kind == MovementKind::kMove) kind = m;
    }
    if (!kind) throw std::runtime_error("unknown movement " + movement.name);
    std::vector<std::string> exempt;
    if (ReachesDown(kind->target, /*at_goal=*/false)) {
      const bool at_pick = kind->target == TargetKind::kPick || kind->target == TargetKind::kPostGrasp;
      const model::Pose& where = at_pick ? object->pose : slot.pose;
      exempt = ContactEntities(scene, {where.position.x, where.position.y, where.position.z}, object->size);
      exempt.push_back(object->id);
    }
    if (kind->target == TargetKind::kPick) exempt.push_back(object->id);  // the fingers close around it
    collision::CollisionChecker measure(WorldOf(Without(released ? placed : scene, exempt)));
    if (!measure.SetHumanCapsules(human).ok()) throw std::runtime_error("human");
    if (carried && !measure.Attach(*carried).ok()) throw std::runtime_error("attach");
    const auto& samples = movement.trajectory.samples;
    for (size_t k = 1; k < samples.size(); ++k) {
      const std::vector<double>& a = samples[k - 1].positions;
      const std::vector<double>& b = samples[k].positions;
      double longest = 0.0;
      for (size_t j = 0; j < a.size(); ++j) longest = std::max(longest, std::abs(b[j] - a[j]));
      const int steps = std::max(1, static_cast<int>(std::ceil(longest / 0.0005)));
      std::vector<double> q(a.size());
      for (int s = 0; s <= steps; ++s) {
        for (size_t j = 0; j < q.size(); ++j) q[j] = a[j] + (b[j] - a[j]) * s / steps;
        const collision::DistanceResult d = measure.Distance(q, 0.05);
        const double here = std::min(d.environment.distance, d.human.distance);
        if (here < least) {
          least = here;
          if (here < kDefaultSafetyMargin) {
            ADD_FAILURE() << movement.name << " at t = " << samples[k - 1].time_s << " s: " << here << " m from "
                          << (d.environment.distance < d.human.distance ? d.environment.other.name : d.human.other.name);
          }
        }
      }
    }
  }
  return least;
}

TEST(Clearance, EveryTrajectoryKeepsTheMarginFromTheClutterTheCubesAndTheHuman) {
  const model::Scene& scene = Cluttered();
  const auto world = WorldOf(scene);
  const robot::InverseKinematics ik(Robot());
  // An orange cube from the row behind the posts, and blue cubes from the blocks behind the low bars.
  const struct {
    std::string colour, slot, human_slot;
  } tasks[] = {{"orange", "A1", "E1"}, {"blue", "F3", "I2"}, {"blue", "J1", "G3"}};  // the human: white slots
  double least = std::numeric_limits<double>::infinity();
  for (const auto& task : tasks) {
    SCOPED_TRACE(task.slot);
    ASSERT_EQ(SlotOf(scene, task.slot).required_tags.at("color"), task.colour);
    ActionPlanningOptions options = Options(ActionStrategy::kMultiGoal);
    options.human = HumanReachingFor(scene, task.human_slot);
    ObjectSelector selector;
    selector.tags = {{"color", task.colour}};
    auto plan = PlanAction(scene, world, ik, PickAndPlace(), selector, task.slot, collision::testing::kHome, options, Capped());
    ASSERT_TRUE(plan.ok()) << plan.status();
    least = std::min(least, LeastClearance(scene, *plan, task.slot, options.human));
  }
  EXPECT_GE(least, kDefaultSafetyMargin);
  EXPECT_LT(least, 0.03);  // the plans did pass close: the check was not vacuous
}

TEST(Clearance, ASeededIterationCappedPlanRepeatsExactly) {
  const model::Scene& scene = Cluttered();
  const robot::InverseKinematics ik(Robot());
  ObjectSelector blue;
  blue.tags = {{"color", "blue"}};
  for (const ActionStrategy strategy : {ActionStrategy::kMultiGoal, ActionStrategy::kSingleGoal}) {
    SCOPED_TRACE(ToString(strategy));
    ActionPlanningOptions options = Options(strategy, 5);
    options.human = HumanReachingFor(scene, "E3");
    auto first = PlanAction(scene, WorldOf(scene), ik, PickAndPlace(), blue, "F3", collision::testing::kHome, options, Capped());
    auto second = PlanAction(scene, WorldOf(scene), ik, PickAndPlace(), blue, "F3", collision::testing::kHome, options, Capped());
    ASSERT_TRUE(first.ok()) << first.status();
    ASSERT_TRUE(second.ok()) << second.status();
    EXPECT_EQ(first->object_id, second->object_id);
    ASSERT_EQ(first->movements.size(), second->movements.size());
    for (size_t m = 0; m < first->movements.size(); ++m) {
      const auto& a = first->movements[m].trajectory.samples;
      const auto& b = second->movements[m].trajectory.samples;
      ASSERT_EQ(a.size(), b.size()) << first->movements[m].name;
      for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].positions, b[k].positions) << first->movements[m].name;
    }
    EXPECT_EQ(first->cost_rad, second->cost_rad);
  }
}

// From home to C1 the carried orange cube must go around a post: within 300 iterations RRT* finds no
// way to the nearest goal, and single-goal on that search alone gives up. The last search of a movement
// is a feasibility search (RRT-Connect), which finds the detour within the same cap; multi-goal, which had
// the straight segment to a far goal, keeps the shorter path.
TEST(Clearance, ALastFeasibilitySearchFindsTheDetourRrtStarMissedWithinItsCap) {
  const model::Scene& scene = Cluttered();
  const auto world = WorldOf(scene);
  const robot::InverseKinematics ik(Robot());
  ObjectSelector orange;
  orange.tags = {{"color", "orange"}};
  const auto plan = [&](ActionStrategy strategy, int attempts) {
    ActionPlanningOptions options = Options(strategy, 1);
    options.attempts_per_movement = attempts;
    options.human = HumanReachingFor(scene, "E1");
    return PlanAction(scene, world, ik, PickAndPlace(), orange, "C1", collision::testing::kHome, options, Capped(300));
  };
  const auto pre_place = [](const ActionPlan& p) {
    for (const PlannedMovement& m : p.movements) {
      if (m.name == "pre_place") return m;
    }
    throw std::runtime_error("no pre_place");
  };
  const auto single_alone = plan(ActionStrategy::kSingleGoal, 1);
  ASSERT_FALSE(single_alone.ok());
  EXPECT_THAT(std::string(single_alone.status().message()), ::testing::HasSubstr("pre_place"));
  const auto single = plan(ActionStrategy::kSingleGoal, 2);
  ASSERT_TRUE(single.ok()) << single.status();
  EXPECT_GT(pre_place(*single).waypoints, 2);  // a detour, not a straight segment
  EXPECT_GE(LeastClearance(scene, *single, "C1", HumanReachingFor(scene, "E1")), kDefaultSafetyMargin);

  const auto multi_alone = plan(ActionStrategy::kMultiGoal, 1);
  const auto multi = plan(ActionStrategy::kMultiGoal, 2);
  ASSERT_TRUE(multi_alone.ok()) << multi_alone.status();
  ASSERT_TRUE(multi.ok()) << multi.status();
  EXPECT_LT(pre_place(*multi).cost_rad, pre_place(*multi_alone).cost_rad);
  EXPECT_GE(LeastClearance(scene, *multi, "C1", HumanReachingFor(scene, "E1")), kDefaultSafetyMargin);
}

// The cluttered cell is a valid scene whose every slot the robot may fill (orange and blue) has goals for
// the whole pick-and-place keeping the margin, with some cube of its colour.
TEST(Clearance, TheClutteredCellIsValidAndEveryRobotSlotReachable) {
  const model::Scene& scene = Cluttered();
  ASSERT_TRUE(model::ValidateScene(scene).ok());
  ASSERT_TRUE(collision::CheckEntityIds(Robot(), scene).ok());
  int clutter = 0;
  for (const model::Obstacle& o : scene.obstacles) clutter += o.id.rfind("post-", 0) == 0 || o.id == "bar";
  EXPECT_EQ(clutter, 4);
  const auto world = WorldOf(scene);
  const robot::InverseKinematics ik(Robot());
  collision::CollisionChecker checker(world, ActionPlanningOptions{}.safety);
  int reachable = 0;
  for (const model::Slot& slot : scene.slots) {
    const std::string colour = slot.required_tags.at("color");
    if (colour == "white") continue;  // the human's
    ObjectSelector selector;
    selector.tags = {{"color", colour}};
    GoalGenerationOptions goal_options;
    goal_options.turn_copies = robot::TurnCopies::kNearest;
    goal_options.seed = collision::testing::kHome;
    auto goals = GenerateGoals(scene, PickAndPlace(), selector, slot.label, ik, checker, goal_options);
    EXPECT_TRUE(goals.ok()) << slot.label << ": " << goals.status();
    reachable += goals.ok();
  }
  EXPECT_EQ(reachable, 38);  // 11 orange and 27 blue slots
}

}  // namespace
}  // namespace tandem::action
