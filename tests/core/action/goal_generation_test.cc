#include "core/action/goal_generation.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <set>

#include "core/collision/collision_world.h"
#include "core/model/eigen_pose.h"
#include "core/robot/inverse_kinematics.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action {
namespace {

using collision::testing::Cube;
using collision::testing::Robot;
using collision::testing::SampledAcm;

model::Object Colored(const std::string& id, const model::Vector3& centre, const std::string& color) {
  model::Object cube = Cube(id, centre);
  cube.tags = {{"color", color}};
  return cube;
}

ObjectSelector ByTags(const model::Tags& tags) {
  ObjectSelector selector;
  selector.tags = tags;
  return selector;
}

ObjectSelector ById(const std::string& id) {
  ObjectSelector selector;
  selector.object_id = id;
  return selector;
}

// Track samples 0.1 m apart: half the default's IK work, still every cube reachable.
GoalGenerationOptions Coarse(int max_goals_per_movement = 0) {
  GoalGenerationOptions options;
  options.track_resolution = 0.1;
  options.max_goals_per_movement = max_goals_per_movement;
  return options;
}

model::Slot Slot(const std::string& label, const model::Vector3& centre) {
  model::Slot slot;
  slot.label = label;
  slot.pose.position = centre;
  slot.required_tags = {{"color", "blue"}};
  return slot;
}

// The cell with two blue cubes (one turned by 30 deg), an orange one and slot A1 for blue.
model::Scene SmallScene() {
  model::Scene scene = collision::testing::Cell();
  scene.objects.push_back(Colored("cube-blue-01", {-0.40, 0.43, 0.775}, "blue"));
  scene.objects.push_back(Colored("cube-blue-02", {0.40, 0.49, 0.775}, "blue"));
  scene.objects.back().pose.orientation = {0, 0, std::sin(M_PI / 12), std::cos(M_PI / 12)};
  scene.objects.push_back(Colored("cube-orange-01", {0.0, 0.26, 0.775}, "orange"));
  scene.slots.push_back(Slot("A1", {-0.27, 0.43, 0.775}));
  scene.slots.push_back(Slot("Z9", {0.0, 2.5, 0.775}));  // beyond the table: out of reach
  return scene;
}

struct Fixture {
  explicit Fixture(const model::Scene& s) : scene(s), ik(Robot()), checker(World(s)) {}
  static std::shared_ptr<const collision::CollisionWorld> World(const model::Scene& s) {
    auto world = collision::CollisionWorld::Create(Robot(), s, SampledAcm());
    if (!world.ok()) throw std::runtime_error(std::string(world.status().message()));
    return *world;
  }
  model::Scene scene;
  robot::InverseKinematics ik;
  collision::CollisionChecker checker;
};

// The grasp a goal of `target` must reach, in the cell frame.
Eigen::Isometry3d Expected(TargetKind target, const Grasp& grasp, double approach) {
  const bool at_slot = target == TargetKind::kPrePlace || target == TargetKind::kPlace || target == TargetKind::kPostPlace;
  Eigen::Isometry3d pose = at_slot ? grasp.place_tcp_pose : grasp.tcp_pose;
  if (target != TargetKind::kPick && target != TargetKind::kPlace) pose.translation().z() += approach;
  return pose;
}

TEST(GoalGenerationTest, BlueCubesOnlyAndEveryGoalReachesItsPoseCollisionFree) {
  Fixture f(SmallScene());
  const ActionModel action = PickAndPlace();
  auto goals = GenerateGoals(f.scene, action, ByTags({{"color", "blue"}}), "A1", f.ik, f.checker,
                             Coarse());
  ASSERT_TRUE(goals.ok()) << goals.status();
  ASSERT_EQ(goals->objects.size(), 2u);
  EXPECT_EQ(goals->objects[0].object_id, "cube-blue-01");
  EXPECT_EQ(goals->objects[1].object_id, "cube-blue-02");
  ASSERT_EQ(goals->movements.size(), 6u);

  for (const ObjectGrasps& object : goals->objects) {
    ASSERT_EQ(object.grasps.size(), 4u);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(object.grasps[k].yaw, k * M_PI / 2, 1e-12);
  }
  // The turned cube's grasps compose its own 30 deg yaw: the tcp's x axis is at 30 deg + k * 90 deg.
  const Eigen::Vector3d x = goals->objects[1].grasps[1].tcp_pose.linear().col(0);
  EXPECT_NEAR(std::atan2(x.y(), x.x()), M_PI / 6 + M_PI / 2, 1e-9);

  const Eigen::Isometry3d base = model::ToIsometry(f.scene.robot_base);
  const robot::Kinematics& fk = f.ik.kinematics();
  for (const MovementGoals& movement : goals->movements) {
    EXPECT_FALSE(movement.goals.empty()) << movement.movement;
    std::set<std::string> objects;
    for (const Goal& goal : movement.goals) {
      objects.insert(goal.object_id);
      const auto& object = goals->objects[goal.object_id == "cube-blue-01" ? 0 : 1];
      ASSERT_EQ(object.object_id, goal.object_id);
      const Grasp& grasp = object.grasps.at(goal.grasp_index);
      const Eigen::Isometry3d tcp = base * fk.TipPose(goal.q);
      const Eigen::Isometry3d want = Expected(movement.target, grasp, action.approach_offset_m);
      EXPECT_LT((tcp.translation() - want.translation()).norm(), 1e-6) << movement.movement;
      EXPECT_LT((tcp.linear() - want.linear()).norm(), 1e-6) << movement.movement;
    }
    EXPECT_EQ(objects, (std::set<std::string>{"cube-blue-01", "cube-blue-02"})) << movement.movement;
    EXPECT_TRUE(std::is_sorted(movement.goals.begin(), movement.goals.end(), [](const Goal& a, const Goal& b) {
      return std::tie(a.object_id, a.grasp_index, a.q) < std::tie(b.object_id, b.grasp_index, b.q);
    })) << movement.movement;
  }

  // Collision-free under the movement's conditions: the picked cube allowed at pick, carried after it.
  for (const MovementGoals& movement : goals->movements) {
    for (const Goal& goal : movement.goals) {
      const auto& object = *std::find_if(f.scene.objects.begin(), f.scene.objects.end(),
                                         [&](const model::Object& o) { return o.id == goal.object_id; });
      const auto& grasps = goals->objects[goal.object_id == "cube-blue-01" ? 0 : 1].grasps;
      f.checker.Detach();
      ASSERT_TRUE(f.checker.SetAllowedObjects({}).ok());
      // At the grasp and the place the cube rests on the table: in contact with it, nothing else.
      const std::vector<std::string> table = {"table"};
      const bool down = ReachesDown(movement.target, /*at_goal=*/true);
      ASSERT_TRUE(f.checker.SetMarginExempt(down ? table : std::vector<std::string>{}).ok());
      if (movement.target == TargetKind::kPick) {
        const std::vector<std::string> allowed = {object.id};
        ASSERT_TRUE(f.checker.SetAllowedObjects(allowed).ok());
      } else if (movement.target != TargetKind::kPrePick) {
        // As the action planner carries it: CarriedObject's box at its size; resting on the exempt table
        // it counts kCarriedContactTolerance smaller, so the contact is no collision.
        ASSERT_TRUE(f.checker.Attach(CarriedObject(object, grasps[goal.grasp_index])).ok());
      }
      EXPECT_TRUE(f.checker.IsValid(goal.q)) << movement.movement;
    }
  }
  // The checker is left clean.
  f.checker.Detach();
  ASSERT_TRUE(f.checker.SetMarginExempt({}).ok());
}

TEST(GoalGenerationTest, PlacedObjectKeepsItsGrasp) {
  Fixture f(SmallScene());
  auto goals = GenerateGoals(f.scene, PickAndPlace(), ById("cube-blue-02"), "A1", f.ik, f.checker,
                             Coarse());
  ASSERT_TRUE(goals.ok()) << goals.status();
  for (const Grasp& grasp : goals->objects[0].grasps) {
    // The object under the place pose sits at the slot centre with the slot's (zero) yaw.
    const Eigen::Isometry3d placed = grasp.place_tcp_pose * grasp.object_in_tcp;
    EXPECT_LT((placed.translation() - Eigen::Vector3d(-0.27, 0.43, 0.775)).norm(), 1e-9);
    EXPECT_LT((placed.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  }
}

TEST(GoalGenerationTest, MaxGoalsPerMovementKeepsEveryObject) {
  Fixture f(SmallScene());
  auto goals = GenerateGoals(f.scene, PickAndPlace(), ByTags({{"color", "blue"}}), "A1", f.ik, f.checker,
                             Coarse(10));
  ASSERT_TRUE(goals.ok()) << goals.status();
  for (const MovementGoals& movement : goals->movements) {
    EXPECT_LE(movement.goals.size(), 10u);
    std::set<std::string> objects;
    for (const Goal& goal : movement.goals) objects.insert(goal.object_id);
    EXPECT_EQ(objects.size(), 2u) << movement.movement;
  }
}

TEST(GoalGenerationTest, NamedErrors) {
  Fixture f(SmallScene());
  const ActionModel action = PickAndPlace();
  const GoalGenerationOptions options = Coarse();
  auto unknown_slot = GenerateGoals(f.scene, action, ByTags({{"color", "blue"}}), "Q7", f.ik, f.checker, options);
  EXPECT_EQ(unknown_slot.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(unknown_slot.status().message(), "slot Q7 unknown");

  auto no_object = GenerateGoals(f.scene, action, ByTags({{"color", "white"}}), "A1", f.ik, f.checker, options);
  EXPECT_EQ(no_object.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(no_object.status().message(), "no free object with tags {color: white}");

  auto unreachable = GenerateGoals(f.scene, action, ByTags({{"color", "blue"}}), "Z9", f.ik, f.checker, options);
  EXPECT_EQ(unreachable.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(unreachable.status().message(), "no collision-free configuration for movement pre_place of any object");

  auto unknown_object = GenerateGoals(f.scene, action, ById("cube-red-01"), "A1", f.ik, f.checker, options);
  EXPECT_EQ(unknown_object.status().code(), absl::StatusCode::kNotFound);
}

TEST(GoalGenerationTest, ExcludedObjectsAreNeverGoals) {
  Fixture f(SmallScene());
  const ActionModel action = PickAndPlace();
  ObjectSelector blue = ByTags({{"color", "blue"}});
  blue.excluded_ids = {"cube-blue-01"};
  auto goals = GenerateGoals(f.scene, action, blue, "A1", f.ik, f.checker, Coarse());
  ASSERT_TRUE(goals.ok()) << goals.status();
  ASSERT_EQ(goals->objects.size(), 1u);
  EXPECT_EQ(goals->objects[0].object_id, "cube-blue-02");
  for (const MovementGoals& movement : goals->movements) {
    for (const Goal& goal : movement.goals) EXPECT_EQ(goal.object_id, "cube-blue-02") << movement.movement;
  }
  // With every match excluded the message says why none is left; an excluded id is refused by name.
  blue.excluded_ids.insert("cube-blue-02");
  auto none = GenerateGoals(f.scene, action, blue, "A1", f.ik, f.checker, Coarse());
  EXPECT_EQ(none.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(none.status().message(), "no free object with tags {color: blue} but the 2 a human may be reaching for");
  ObjectSelector named = ById("cube-blue-02");
  named.excluded_ids = {"cube-blue-02"};
  auto refused = GenerateGoals(f.scene, action, named, "A1", f.ik, f.checker, Coarse());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
}

const model::Slot* FirstBlueSlot(const model::Scene& scene) {
  const auto slot = std::find_if(scene.slots.begin(), scene.slots.end(), [](const model::Slot& s) {
    return s.required_tags == model::Tags{{"color", "blue"}};
  });
  return slot == scene.slots.end() ? nullptr : &*slot;
}

// The copies nearest to home keep the tests fast; the full kAll set takes ~12 s on mosaic-50.
GoalGenerationOptions NearestToHome() {
  GoalGenerationOptions options;
  options.turn_copies = robot::TurnCopies::kNearest;
  options.seed = collision::testing::kHome;
  return options;
}

TEST(GoalGenerationTest, Mosaic50BlueSlot) {
  Fixture f(tandem::testing::ShippedScene("mosaic-50"));
  const model::Slot* slot = FirstBlueSlot(f.scene);
  ASSERT_NE(slot, nullptr);
  GoalGenerationOptions options = NearestToHome();
  if (std::getenv("TANDEM_ACTION_ALL_COPIES") != nullptr) options.turn_copies = robot::TurnCopies::kAll;
  const auto start = std::chrono::steady_clock::now();
  auto goals = GenerateGoals(f.scene, PickAndPlace(), ByTags({{"color", "blue"}}), slot->label, f.ik, f.checker,
                             options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(goals.ok()) << goals.status();
  EXPECT_EQ(goals->objects.size(), 27u);
  std::cout << "mosaic-50 slot " << slot->label << ": " << goals->objects.size() << " blue cubes, " << seconds
            << " s\n";
  for (const MovementGoals& m : goals->movements) {
    std::set<std::string> objects;
    for (const Goal& g : m.goals) objects.insert(g.object_id);
    std::cout << "  " << m.movement << ": " << m.goals.size() << " goals over " << objects.size() << " cubes\n";
    // The fingers fit the 1 cm gaps of the supply: every blue cube can be taken, whatever its neighbours.
    EXPECT_EQ(objects.size(), 27u) << m.movement;
  }
}

// kWitness checks far fewer goals, and what it leaves unchecked GoalChecker decides as kEvery would have:
// the same goals come out valid, movement by movement, and every pair keeps a checked goal in each.
TEST(GoalGenerationTest, WitnessChecksAndGoalCheckerFindTheGoalsEveryCheckFinds) {
  Fixture f(tandem::testing::ShippedScene("mosaic-50"));
  const model::Slot* slot = FirstBlueSlot(f.scene);
  ASSERT_NE(slot, nullptr);
  GoalGenerationOptions options = NearestToHome();
  const ActionModel action = PickAndPlace();
  auto every = GenerateGoals(f.scene, action, ByTags({{"color", "blue"}}), slot->label, f.ik, f.checker, options);
  options.checks = GoalChecks::kWitness;
  auto witness = GenerateGoals(f.scene, action, ByTags({{"color", "blue"}}), slot->label, f.ik, f.checker, options);
  ASSERT_TRUE(every.ok()) << every.status();
  ASSERT_TRUE(witness.ok()) << witness.status();
  ASSERT_EQ(witness->movements.size(), every->movements.size());
  GoalChecker goal_checker(f.scene, *slot, *witness, f.checker);
  size_t checked = 0, total = 0;
  size_t movement_index = 0;
  for (const Movement& movement : action.movements) {
    if (movement.kind != MovementKind::kMove) continue;
    const MovementGoals& all = every->movements[movement_index];
    const MovementGoals& lazy = witness->movements[movement_index++];
    SCOPED_TRACE(movement.name);
    std::vector<std::vector<double>> expected, found;
    for (const Goal& goal : all.goals) expected.push_back(goal.q);
    std::set<std::pair<std::string, int>> pairs, witnessed;
    for (const Goal& goal : lazy.goals) {
      ++total;
      pairs.insert({goal.object_id, goal.grasp_index});
      if (goal.checked) {
        ++checked;
        witnessed.insert({goal.object_id, goal.grasp_index});
      }
      absl::StatusOr<bool> valid = goal_checker.IsValid(movement, goal);
      ASSERT_TRUE(valid.ok()) << valid.status();
      if (*valid) found.push_back(goal.q);
    }
    EXPECT_EQ(found, expected);
    EXPECT_EQ(witnessed, pairs);
  }
  EXPECT_GT(total, 1000u);
  EXPECT_LT(checked * 4, total) << checked << " of " << total << " goals checked";
  // A goal of an object the goals do not hold is refused by name.
  Goal stranger{"cube-orange-01", 0, std::vector<double>(7, 0.0), false};
  EXPECT_EQ(goal_checker.IsValid(action.movements.front(), stranger).status().code(), absl::StatusCode::kNotFound);
}

TEST(GoalGenerationTest, LastSlotOfAFilledMosaicIsPlaceable) {
  // Every slot but D3 (blue, in the middle of the mosaic) holds a cube, so D3 has neighbours on all eight
  // sides, 1 cm away; one blue cube is left in the supply.
  model::Scene scene = tandem::testing::ShippedScene("mosaic-50");
  const std::string last = "D3";
  size_t next_object = 0;
  bool kept_one_blue = false;
  for (const model::Slot& slot : scene.slots) {
    if (slot.label == last) continue;
    model::Object* object = &scene.objects.at(next_object++);
    if (!kept_one_blue && object->tags.at("color") == "blue") {
      kept_one_blue = true;
      object = &scene.objects.at(next_object++);
    }
    ASSERT_TRUE(model::PlaceObjectInSlot(scene, object->id, slot.label));
  }
  ASSERT_TRUE(kept_one_blue);
  Fixture f(scene);
  GoalGenerationOptions options = NearestToHome();
  auto goals = GenerateGoals(f.scene, PickAndPlace(), ByTags({{"color", "blue"}}), last, f.ik, f.checker, options);
  ASSERT_TRUE(goals.ok()) << goals.status();
  ASSERT_EQ(goals->objects.size(), 1u);
  for (const MovementGoals& m : goals->movements) EXPECT_FALSE(m.goals.empty()) << m.movement;
}

}  // namespace
}  // namespace tandem::action
