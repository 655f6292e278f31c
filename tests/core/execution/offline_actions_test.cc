// The movement-level baseline's offline actions (core/execution/offline_actions): planned in the robot's
// order with the plan's cubes, each from where the one before ends; replayed only while they still apply,
// and refused, naming the movement, when what the offline phase could not see (the human, a cube placed
// since) is in the way.

#include "core/execution/offline_actions.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/action/human_posture.h"
#include "core/collision/collision_world.h"
#include "core/robot/joint_vector.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::execution {
namespace {

using ::testing::HasSubstr;

struct Cell {
  Cell() : scene(collision::testing::ShippedScene("mosaic-4")), ik(collision::testing::Robot()) {}
  absl::StatusOr<std::shared_ptr<const collision::CollisionWorld>> World(const model::Scene& s) const {
    return collision::CollisionWorld::Create(collision::testing::Robot(), s, collision::testing::SampledAcm());
  }
  model::Scene scene;
  robot::InverseKinematics ik;
};

const Cell& Four() {
  static const Cell* cell = new Cell();
  return *cell;
}

// Seeded and capped: the same actions every run.
action::PickAndPlaceRequest Policy() {
  action::PickAndPlaceRequest policy;
  policy.strategy = action::ActionStrategy::kSingleGoal;
  policy.max_iterations = 300;
  policy.movement_budget_s = 60.0;
  return policy;
}

// For each of `slots`, a free cube it accepts, none twice: a plan's choice.
std::map<std::string, std::string> CubesFor(const model::Scene& scene, const std::vector<std::string>& slots) {
  std::map<std::string, std::string> cubes;
  std::set<std::string> used;
  for (const std::string& label : slots) {
    const model::Slot& slot = *model::FindSlot(scene, label);
    for (const model::Object& object : scene.objects) {
      const bool accepts = std::all_of(slot.required_tags.begin(), slot.required_tags.end(), [&](const auto& tag) {
        const auto found = object.tags.find(tag.first);
        return found != object.tags.end() && found->second == tag.second;
      });
      if (accepts && object.state == model::ObjectState::kFree && used.insert(object.id).second) {
        cubes["PickPlace_" + label] = object.id;
        break;
      }
    }
  }
  return cubes;
}

struct Planned {
  OfflineActions offline;
  std::vector<std::string> tasks;
};

const Planned& TwoRobotTasks() {
  static const Planned* planned = [] {
    const Cell& cell = Four();
    std::vector<std::string> tasks = {"PickPlace_A2", "PickPlace_B2"};
    auto offline = PlanOfflineActions(cell.scene, [&](const model::Scene& s) { return cell.World(s); }, cell.ik, Policy(),
                                      tasks, CubesFor(cell.scene, {"A2", "B2"}), {});
    if (!offline.ok()) throw std::runtime_error(std::string(offline.status().message()));
    return new Planned{*std::move(offline), tasks};
  }();
  return *planned;
}

std::vector<double> Home() {
  return *robot::JointVector(collision::testing::Robot(), Four().scene.robot, "robot");
}

std::vector<collision::HumanCapsule> Human(const model::Scene& scene, const std::vector<double>& start,
                                           const std::string& reach = {}) {
  auto world = *Four().World(scene);
  return *action::HumanForPlanning({false, reach}, scene, world, start, Policy().safety);
}

TEST(OfflineActions, EachTaskIsPlannedWithItsCubeFromWhereTheOneBeforeEnds) {
  const Planned& planned = TwoRobotTasks();
  ASSERT_EQ(planned.offline.actions.size(), 2u);
  std::vector<double> at = Home();
  for (const std::string& task : planned.tasks) {
    const action::ActionPlan& action = planned.offline.actions.at(task);
    EXPECT_EQ(action.object_id, planned.offline.cube_of_task.at(task));
    EXPECT_TRUE(ReplayApplies(planned.offline.scene, planned.offline.scene, action, at).ok()) << task;
    const auto& first = action.movements.front().trajectory.samples.front().positions;
    for (size_t j = 0; j < at.size(); ++j) EXPECT_NEAR(first[j], at[j], 1e-6) << task << " joint " << j;
    at = action.movements.back().goal;
  }
}

TEST(OfflineActions, AReplayInTheSceneItWasPlannedForPasses) {
  const Planned& planned = TwoRobotTasks();
  const Cell& cell = Four();
  const action::ActionPlan& action = planned.offline.actions.at("PickPlace_A2");
  const absl::Status status = CheckReplay(planned.offline.scene, cell.scene, *cell.World(cell.scene), cell.ik, action, Home(),
                                          Human(cell.scene, Home()), Policy().safety);
  EXPECT_TRUE(status.ok()) << status;
}

TEST(OfflineActions, AReplayThatWouldMeetACubePlacedSinceOrTheHumanIsRefusedNamingTheMovement) {
  const Planned& planned = TwoRobotTasks();
  const Cell& cell = Four();
  const action::ActionPlan& action = planned.offline.actions.at("PickPlace_A2");
  // Another cube put into A2 meanwhile (say by the human): the place would push into it.
  model::Scene placed = cell.scene;
  std::string other;
  for (const model::Object& object : placed.objects) {
    if (object.id != action.object_id && object.state == model::ObjectState::kFree) other = object.id;
  }
  ASSERT_FALSE(other.empty());
  ASSERT_TRUE(model::PlaceObjectInSlot(placed, other, "A2"));
  const absl::Status blocked = CheckReplay(planned.offline.scene, placed, *cell.World(placed), cell.ik, action, Home(),
                                           Human(placed, Home()), Policy().safety);
  EXPECT_EQ(blocked.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(blocked.message(), HasSubstr("the replayed movement "));
  EXPECT_THAT(blocked.message(), HasSubstr(other));
  // The human reaching for A1, beside it (no action to A2 can be planned then: DurationEstimate's tests).
  const absl::Status reached = CheckReplay(planned.offline.scene, cell.scene, *cell.World(cell.scene), cell.ik, action,
                                           Home(), Human(cell.scene, Home(), "A1"), Policy().safety);
  EXPECT_EQ(reached.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(reached.message(), HasSubstr("the replayed movement "));
}

TEST(OfflineActions, AnActionNoLongerAppliesWhenTheRobotStandsElsewhereOrItsCubeMoved) {
  const Planned& planned = TwoRobotTasks();
  const Cell& cell = Four();
  const action::ActionPlan& second = planned.offline.actions.at("PickPlace_B2");
  // B2's action starts where A2's ends, not at home: a replan that put B2 first makes it stale.
  EXPECT_THAT(ReplayApplies(planned.offline.scene, cell.scene, second, Home()).message(), HasSubstr("from where the robot stands"));
  const action::ActionPlan& first = planned.offline.actions.at("PickPlace_A2");
  model::Scene moved = cell.scene;
  for (model::Object& object : moved.objects) {
    if (object.id == first.object_id) object.pose.position.x += 0.05;
  }
  EXPECT_THAT(ReplayApplies(planned.offline.scene, moved, first, Home()).message(), HasSubstr("no longer free where it was planned"));
  EXPECT_TRUE(ReplayApplies(planned.offline.scene, cell.scene, first, Home()).ok());
}

TEST(OfflineActions, ATaskWithNoCubeOrThatIsNoPickAndPlaceIsRefusedNamingIt) {
  const Cell& cell = Four();
  auto world_of = [&](const model::Scene& s) { return cell.World(s); };
  auto no_cube = PlanOfflineActions(cell.scene, world_of, cell.ik, Policy(), {"PickPlace_A2"}, {}, {});
  EXPECT_EQ(no_cube.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(no_cube.status().message(), HasSubstr("PickPlace_A2 has no cube"));
  auto not_mosaic = PlanOfflineActions(cell.scene, world_of, cell.ik, Policy(), {"Sweep"}, {{"Sweep", "x"}}, {});
  EXPECT_EQ(not_mosaic.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(not_mosaic.status().message(), HasSubstr("Sweep is not a mosaic pick-and-place"));
}

}  // namespace
}  // namespace tandem::execution
