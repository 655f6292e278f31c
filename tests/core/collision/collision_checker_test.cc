#include "core/collision/collision_checker.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/collision/internal/fcl_geometry.h"
#include "core/robot/kinematics.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::collision {
namespace {

using ::testing::Contains;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::Not;
using ::testing::Pair;
using NamePair = std::pair<std::string, std::string>;

constexpr double kPi = std::numbers::pi;
const Eigen::Vector3d kAboveTable(0, 0.45, 0.95);  // a tcp position over the table, clear of everything

std::shared_ptr<const CollisionWorld> MakeWorld(const model::Scene& scene,
                                                const AllowedCollisionMatrix& acm = testing::SampledAcm()) {
  absl::StatusOr<std::shared_ptr<const CollisionWorld>> world = CollisionWorld::Create(testing::Robot(), scene, acm);
  if (!world.ok()) throw std::runtime_error(std::string(world.status().message()));
  return *world;
}

// The robot alone, for self-collision.
model::Scene NoObstacles() {
  model::Scene scene = testing::Cell();
  scene.obstacles.clear();
  return scene;
}

model::Vector3 ToModel(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

std::vector<NamePair> Names(const std::vector<Contact>& contacts) {
  std::vector<NamePair> names;
  for (const Contact& c : contacts) names.emplace_back(c.robot.name, c.other.name);
  return names;
}

// --- Self-collision -----------------------------------------------------------------------------------

TEST(SelfCollision, HomeIsFree) {
  CollisionChecker checker(MakeWorld(testing::Cell()));
  EXPECT_TRUE(checker.IsValid(testing::kHome));
  EXPECT_EQ(checker.FirstContact(testing::kHome), std::nullopt);
  EXPECT_THAT(checker.Contacts(testing::kHome), IsEmpty());
}

TEST(SelfCollision, ElbowFoldedBackDrivesTheWristIntoTheShoulder) {
  CollisionChecker checker(MakeWorld(NoObstacles()));
  const std::vector<double> folded = {0, 0, -kPi / 2, kPi, -kPi / 2, -kPi / 2, 0};
  EXPECT_FALSE(checker.IsValid(folded));
  const std::optional<Contact> first = checker.FirstContact(folded);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->robot.kind, EntityKind::kRobotLink);
  EXPECT_EQ(first->other.kind, EntityKind::kRobotLink);
  EXPECT_GT(first->penetration_depth, 0.0);
  const std::vector<NamePair> names = Names(checker.Contacts(folded));
  EXPECT_THAT(names, Contains(Pair("shoulder_link", "wrist_1_link")));
  EXPECT_THAT(names, Contains(Pair("upper_arm_link", "wrist_1_link")));
}

TEST(SelfCollision, UpperArmSwungDownThroughTheCarriage) {
  CollisionChecker checker(MakeWorld(NoObstacles()));
  const std::vector<double> down = {0, 0, kPi / 2, 0, 0, 0, 0};
  EXPECT_THAT(Names(checker.Contacts(down)), Contains(Pair("carriage", "upper_arm_link")));
}

TEST(SelfCollision, WristTurnedAwayIsFree) {
  CollisionChecker checker(MakeWorld(testing::Cell()));
  EXPECT_TRUE(checker.IsValid(std::vector<double>{0, 0, -kPi / 2, kPi / 2, kPi, -kPi / 2, 0}));
}

TEST(SelfCollision, TheAcmDecidesWhatIsChecked) {
  // Without an ACM the carriage, which rides inside the track, always hits it; adjacent bodies, which
  // overlap at their joints, are left out regardless.
  CollisionChecker unfiltered(MakeWorld(testing::Cell(), AllowedCollisionMatrix()));
  const std::vector<Contact> contacts = unfiltered.Contacts(testing::kHome);
  EXPECT_THAT(Names(contacts), Contains(Pair("carriage", "track")));
  const robot::RobotModel& robot = testing::Robot();
  for (const Contact& c : contacts) {
    if (c.other.kind != EntityKind::kRobotLink) continue;
    const int a = robot.links()[*robot.FindLink(c.robot.name)].body;
    const int b = robot.links()[*robot.FindLink(c.other.name)].body;
    EXPECT_GT(std::abs(a - b), 1) << c.robot.name << " " << c.other.name;
  }
  CollisionChecker filtered(MakeWorld(testing::Cell()));
  EXPECT_TRUE(filtered.IsValid(testing::kHome));
  EXPECT_LT(filtered.world().num_self_collision_pairs(), unfiltered.world().num_self_collision_pairs());
}

// --- The static scene ---------------------------------------------------------------------------------

TEST(SceneCollision, CubeAtTheTcpSitsBetweenTheOpenFingers) {
  const std::vector<double> q = testing::TcpDownAt(kAboveTable);
  model::Scene scene = testing::Cell();
  scene.objects.push_back(testing::Cube("cube-blue-01", ToModel(kAboveTable)));
  CollisionChecker checker(MakeWorld(scene));
  EXPECT_TRUE(checker.IsValid(q));  // the grasp pose: the fingers straddle the cube
}

TEST(SceneCollision, CubeUnderThePalmOrAFingerCollidesUnlessAllowed) {
  const std::vector<double> q = testing::TcpDownAt(kAboveTable);
  const Eigen::Vector3d finger_axis = robot::Kinematics(testing::Robot()).TipPose(q).linear().col(1);
  model::Scene scene = testing::Cell();
  scene.objects.push_back(testing::Cube("under-palm", ToModel(kAboveTable + Eigen::Vector3d(0, 0, 0.04))));
  scene.objects.push_back(testing::Cube("at-finger", ToModel(kAboveTable + 0.03 * finger_axis)));
  CollisionChecker checker(MakeWorld(scene));

  EXPECT_THAT(Names(checker.Contacts(q)), ElementsAre(Pair("gripper", "under-palm"), Pair("gripper", "at-finger")));
  const std::optional<Contact> first = checker.FirstContact(q);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->other.kind, EntityKind::kObject);

  const std::vector<std::string> both = {"under-palm", "at-finger"};
  ASSERT_TRUE(checker.SetAllowedObjects(both).ok());
  EXPECT_TRUE(checker.IsValid(q));
  ASSERT_TRUE(checker.SetAllowedObjects({}).ok());
  EXPECT_FALSE(checker.IsValid(q));

  const std::vector<std::string> unknown = {"cube-red-99"};
  const absl::Status status = checker.SetAllowedObjects(unknown);
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(status.message()), HasSubstr("cube-red-99"));
}

TEST(SceneCollision, Mosaic50HomeIsFreeAndReachingIntoTheTableIsNot) {
  const model::Scene scene = testing::ShippedScene("mosaic-50");
  ASSERT_EQ(scene.objects.size(), 50u);
  CollisionChecker checker(MakeWorld(scene));
  EXPECT_TRUE(checker.IsValid(testing::kHome));
  const std::vector<double> into_table = testing::TcpDownAt({0, 0.55, 0.70});
  EXPECT_THAT(Names(checker.Contacts(into_table)), Contains(Pair("gripper", "table")));
}

TEST(CollisionWorld, RejectsAmbiguousIdsAndInvalidGeometry) {
  model::Scene scene = testing::Cell();
  scene.objects.push_back(testing::Cube("table", {0, 0.5, 0.775}));
  auto status = CollisionWorld::Create(testing::Robot(), scene, {}).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("objects[0].id: \"table\" is already the id of obstacles[0]"));

  scene.objects[0].id = "gripper";
  EXPECT_THAT(std::string(CollisionWorld::Create(testing::Robot(), scene, {}).status().message()),
              HasSubstr("robot link gripper"));
  // The same check alone, which the server runs before it stores a scene or an object.
  EXPECT_THAT(std::string(CheckEntityIds(testing::Robot(), scene).message()), HasSubstr("robot link gripper"));
  scene.objects[0].id = "cube-a";
  EXPECT_TRUE(CheckEntityIds(testing::Robot(), scene).ok());

  scene = testing::Cell();
  scene.obstacles[0].shape = model::Box{{1.8, 0.0, 0.75}};
  status = CollisionWorld::Create(testing::Robot(), scene, {}).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("obstacles[0].shape.box.size.y"));
}

// What ImportScene stores and the fuzzers accept: the scene's own checks, the ids, and a robot
// configuration the robot can have when one is given.
TEST(CollisionWorld, AStorableSceneIsValidMakesAWorldAndGivesAConfigurationTheRobotCanHave) {
  model::Scene scene = testing::ShippedScene("mosaic-4");
  EXPECT_TRUE(ValidateStorableScene(testing::Robot(), scene).ok());
  model::Scene unplaced = scene;
  unplaced.robot.positions.clear();
  unplaced.robot.joint_names.clear();
  EXPECT_TRUE(ValidateStorableScene(testing::Robot(), unplaced).ok()) << "no configuration: nothing to check";
  model::Scene far = scene;
  ASSERT_FALSE(far.robot.positions.empty());
  far.robot.positions[0] = 1e6;
  EXPECT_THAT(std::string(ValidateStorableScene(testing::Robot(), far).message()), HasSubstr("scene.robot"));
  model::Scene named = scene;
  named.objects[0].id = "gripper";
  EXPECT_THAT(std::string(ValidateStorableScene(testing::Robot(), named).message()), HasSubstr("robot link gripper"));
  model::Scene invalid = scene;
  invalid.objects[0].size.x = -1.0;
  EXPECT_EQ(ValidateStorableScene(testing::Robot(), invalid).code(), absl::StatusCode::kInvalidArgument);
}

TEST(CollisionWorld, AWorldWithAnObjectMovedEqualsOneBuiltWithItThere) {
  const model::Scene scene = testing::ShippedScene("mosaic-50");
  const std::shared_ptr<const CollisionWorld> world = MakeWorld(scene);
  const model::Object& cube = scene.objects.front();
  const model::Slot& slot = scene.slots.front();
  model::Scene placed = scene;
  ASSERT_TRUE(model::PlaceObjectInSlot(placed, cube.id, slot.label));
  auto derived = world->WithObjectAt(cube.id, slot.pose);
  ASSERT_TRUE(derived.ok()) << derived.status();
  const std::shared_ptr<const CollisionWorld> rebuilt = MakeWorld(placed);

  // The palm pressed onto the cube's old place and onto the slot (the tcp 4 cm below a cube's centre puts
  // the cube under the palm), then random configurations.
  const auto under_palm = [](const model::Pose& pose) {
    return testing::TcpDownAt(Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z - 0.04));
  };
  std::vector<std::vector<double>> configurations = {under_palm(cube.pose), under_palm(slot.pose)};
  std::mt19937_64 rng(7);
  for (int i = 0; i < 300; ++i) {
    std::vector<double> q(7);
    for (size_t j = 0; j < q.size(); ++j) {
      const robot::JointLimits& limits = testing::Robot().joints()[j].limits;
      q[j] = std::uniform_real_distribution<double>(limits.lower, limits.upper)(rng);
    }
    configurations.push_back(q);
  }
  CollisionChecker derived_checker(*derived), rebuilt_checker(rebuilt), original_checker(world);
  for (const auto& q : configurations) {
    EXPECT_EQ(Names(derived_checker.Contacts(q)), Names(rebuilt_checker.Contacts(q)));
    EXPECT_EQ(derived_checker.Distance(q, 0.5).environment.distance, rebuilt_checker.Distance(q, 0.5).environment.distance);
  }
  // At the old place the palm meets the cube in the original world only; at the slot, in the derived one
  // only: the original is unchanged.
  const auto touches_cube = [&](CollisionChecker& checker, const std::vector<double>& q) {
    for (const Contact& c : checker.Contacts(q)) {
      if (c.other.name == cube.id) return true;
    }
    return false;
  };
  EXPECT_TRUE(touches_cube(original_checker, configurations[0]));
  EXPECT_FALSE(touches_cube(derived_checker, configurations[0]));
  EXPECT_FALSE(touches_cube(original_checker, configurations[1]));
  EXPECT_TRUE(touches_cube(derived_checker, configurations[1]));

  EXPECT_EQ(world->WithObjectAt("table", slot.pose).status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(world->WithObjectAt("cube-none", slot.pose).status().message()), HasSubstr("cube-none"));
  model::Pose zero = slot.pose;
  zero.orientation = {0, 0, 0, 0};
  const absl::Status bad = world->WithObjectAt(cube.id, zero).status();
  EXPECT_EQ(bad.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.message()), HasSubstr("pose"));
}

// --- The human ----------------------------------------------------------------------------------------

HumanCapsule Hand(const Eigen::Vector3d& centre) {
  HumanCapsule hand{"right_hand", Eigen::Isometry3d::Identity(), 0.05, 0.2};
  hand.pose.translation() = centre;
  return hand;
}

TEST(HumanCollision, CapsuleThroughTheGripperCollidesUntilItMoves) {
  const std::vector<double> q = testing::TcpDownAt(kAboveTable);
  CollisionChecker checker(MakeWorld(testing::Cell()));
  const std::vector<HumanCapsule> at_gripper = {Hand(kAboveTable)};
  ASSERT_TRUE(checker.SetHumanCapsules(at_gripper).ok());
  const std::optional<Contact> first = checker.FirstContact(q);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->other, (Entity{EntityKind::kHuman, "right_hand"}));

  const std::vector<HumanCapsule> away = {Hand({0, 1.1, 1.0})};
  ASSERT_TRUE(checker.SetHumanCapsules(away).ok());
  EXPECT_TRUE(checker.IsValid(q));

  std::vector<HumanCapsule> flat = {Hand(kAboveTable)};
  flat[0].radius = 0.0;
  const absl::Status status = checker.SetHumanCapsules(flat);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("right_hand"));
  EXPECT_TRUE(checker.IsValid(q));  // the previous capsules stay
}

// --- Distances ----------------------------------------------------------------------------------------

TEST(Distance, ShrinksMonotonicallyAsTheHumanApproaches) {
  const std::vector<double> q = testing::TcpDownAt(kAboveTable);
  CollisionChecker checker(MakeWorld(testing::Cell()));
  const double environment = checker.Distance(q).environment.distance;
  double previous = std::numeric_limits<double>::infinity();
  for (double y = 1.25; previous > 0.0; y -= 0.05) {
    ASSERT_GT(y, kAboveTable.y()) << "the hand never reached the gripper";
    const std::vector<HumanCapsule> hand = {Hand({0, y, kAboveTable.z()})};
    ASSERT_TRUE(checker.SetHumanCapsules(hand).ok());
    const DistanceResult d = checker.Distance(q);
    EXPECT_LT(d.human.distance, previous) << "hand at y " << y;
    EXPECT_EQ(d.human.other.name, "right_hand");
    EXPECT_EQ(d.environment.distance, environment);  // the human is not part of the environment
    previous = d.human.distance;
  }
  EXPECT_FALSE(checker.IsValid(q));  // the hand that gives distance 0 touches the gripper
}

TEST(Distance, MeasuresTheGapBelowTheFingertips) {
  // A plate under the gripper pointing down: the fingertips end 0.015 m below the tcp.
  const std::vector<double> q = testing::TcpDownAt(kAboveTable);
  for (double gap : {0.05, 0.02, 0.01, 0.002}) {
    model::Scene scene = testing::Cell();
    const double top = kAboveTable.z() - 0.015 - gap;
    scene.obstacles.push_back({"plate", model::Box{{0.3, 0.3, 0.02}}, {{0, kAboveTable.y(), top - 0.01}, {}}});
    CollisionChecker checker(MakeWorld(scene));
    const Clearance clearance = checker.Distance(q).environment;
    EXPECT_NEAR(clearance.distance, gap, 1e-4);
    EXPECT_EQ(clearance.robot, (Entity{EntityKind::kRobotLink, "gripper"}));
    EXPECT_EQ(clearance.other, (Entity{EntityKind::kObstacle, "plate"}));
    EXPECT_NEAR(clearance.robot_point.z() - clearance.other_point.z(), gap, 1e-4);
    EXPECT_EQ(checker.Distance(q).human.distance, std::numeric_limits<double>::infinity());  // no human
  }
}

// A cube standing on the table, as at a place goal, in poses whose rounding makes FCL's signed distance
// throw (seen in the duration estimate): they touch, and nobody is killed by an exception.
TEST(Distance, FacesLyingFlushAreAContactNotAnException) {
  fcl::CollisionObjectd cube(internal::MakeGeometry(model::Box{{0.05, 0.05, 0.05}}));
  Eigen::Matrix3d turned;
  turned << 0.99999999999999977796, -3.1627436020573087545e-32, -1.3527590573575720391e-17,
      -3.1627436020573087545e-32, 1.0, -1.6808133207321076244e-16,
      -1.3527590573575720391e-17, -1.6808133207321073778e-16, 1.0;
  cube.setTransform(turned, Eigen::Vector3d(0.03, 0.55, 0.775));
  cube.computeAABB();
  fcl::CollisionObjectd table(internal::MakeGeometry(model::Box{{1.8, 0.8, 0.75}}));
  table.setTranslation(Eigen::Vector3d(0.0, 0.55, 0.375));
  table.computeAABB();
  Eigen::Vector3d on_cube, on_table;
  EXPECT_EQ(internal::Distance(cube, table, on_cube, on_table), 0.0);
  EXPECT_NEAR(on_cube.z(), 0.75, 1e-9) << "the witness lies where they touch";
  EXPECT_EQ(on_cube, on_table);
}

TEST(Distance, LeavesOutAllowedObjectsAndPairsBeyondTheLimit) {
  // A cube under one finger, its top 5 mm below the fingertip.
  const std::vector<double> q = testing::TcpDownAt(kAboveTable);
  const Eigen::Vector3d finger_axis = robot::Kinematics(testing::Robot()).TipPose(q).linear().col(1);
  model::Scene scene = testing::Cell();
  const Eigen::Vector3d below_finger =
      kAboveTable + 0.03 * finger_axis - Eigen::Vector3d(0, 0, 0.015 + 0.025 + 0.005);
  scene.objects.push_back(testing::Cube("near", ToModel(below_finger)));
  CollisionChecker checker(MakeWorld(scene));
  EXPECT_NEAR(checker.Distance(q).environment.distance, 0.005, 1e-4);
  const std::vector<std::string> near = {"near"};
  ASSERT_TRUE(checker.SetAllowedObjects(near).ok());
  EXPECT_GT(checker.Distance(q).environment.distance, 0.05);
  EXPECT_EQ(checker.Distance(q, 0.01).environment.distance, std::numeric_limits<double>::infinity());
}

// --- A carried object ---------------------------------------------------------------------------------

AttachedObject CarriedCube(const std::string& id, double size = 0.05) {
  return {id, model::Box{{size, size, size}}, "", Eigen::Isometry3d::Identity()};
}

TEST(AttachedObject, CarriedCubeHitsTheTableWhileTheRobotDoesNot) {
  // tcp 0.02 m above the table top: the fingertips clear it by 5 mm, a held cube sinks 5 mm into it.
  const std::vector<double> q = testing::TcpDownAt({0.1, 0.45, 0.77});
  CollisionChecker checker(MakeWorld(testing::Cell()));
  EXPECT_TRUE(checker.IsValid(q));
  ASSERT_TRUE(checker.Attach(CarriedCube("cube-blue-01")).ok());
  EXPECT_TRUE(checker.has_attached_object());
  const std::optional<Contact> first = checker.FirstContact(q);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->robot, (Entity{EntityKind::kAttachedObject, "cube-blue-01"}));
  EXPECT_EQ(first->other, (Entity{EntityKind::kObstacle, "table"}));
  EXPECT_NEAR(first->penetration_depth, 0.005, 1e-6);
  EXPECT_NEAR(first->normal.z(), -1.0, 1e-6);  // from the cube down into the table
  EXPECT_NEAR(checker.Distance(q).environment.distance, 0.0, 1e-12);
  checker.Detach();
  EXPECT_TRUE(checker.IsValid(q));
}

TEST(AttachedObject, TheGripperHoldingItAndTheScenesCopyAreNotChecked) {
  const std::vector<double> q = testing::TcpDownAt(kAboveTable);
  model::Scene scene = testing::Cell();
  // The scene's record of the grasped cube, still where it was seen: overlapping the palm now.
  scene.objects.push_back(testing::Cube("cube-blue-01", ToModel(kAboveTable + Eigen::Vector3d(0, 0, 0.04))));
  CollisionChecker checker(MakeWorld(scene));
  EXPECT_FALSE(checker.IsValid(q));
  ASSERT_TRUE(checker.Attach(CarriedCube("cube-blue-01")).ok());
  EXPECT_TRUE(checker.IsValid(q));
  checker.Detach();
  EXPECT_FALSE(checker.IsValid(q));
}

TEST(AttachedObject, CollidesWithOtherRobotBodies) {
  // A tall box held at the tcp reaches up past the gripper and wrist 3 (its own body) into wrist 2.
  const std::vector<double> q = testing::TcpDownAt({0, 0.45, 1.05});
  CollisionChecker checker(MakeWorld(testing::Cell()));
  ASSERT_TRUE(checker.Attach({"tall-box", model::Box{{0.1, 0.1, 0.5}}, "tcp", Eigen::Isometry3d::Identity()}).ok());
  const std::vector<NamePair> names = Names(checker.Contacts(q));
  EXPECT_THAT(names, Contains(Pair("tall-box", "wrist_2_link")));
  EXPECT_THAT(names, Not(Contains(Pair("tall-box", "gripper"))));
  EXPECT_THAT(names, Not(Contains(Pair("tall-box", "wrist_3_link"))));
}

TEST(AttachedObject, RejectsUnknownLinksAndMissingGeometry) {
  CollisionChecker checker(MakeWorld(testing::Cell()));
  AttachedObject object = CarriedCube("cube-blue-01");
  object.link = "left_hand";
  EXPECT_EQ(checker.Attach(object).code(), absl::StatusCode::kNotFound);
  object.link.clear();
  object.shape = std::monostate{};
  EXPECT_EQ(checker.Attach(object).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(checker.has_attached_object());
}

// --- Threads ------------------------------------------------------------------------------------------

TEST(CollisionChecker, CheckersSharingOneWorldAgreeAcrossThreads) {
  const model::Scene scene = testing::ShippedScene("mosaic-50");
  const std::shared_ptr<const CollisionWorld> world = MakeWorld(scene);
  std::mt19937_64 rng(5);
  std::vector<std::vector<double>> configurations(400, std::vector<double>(7));
  for (auto& q : configurations) {
    for (size_t j = 0; j < q.size(); ++j) {
      const robot::JointLimits& limits = testing::Robot().joints()[j].limits;
      q[j] = std::uniform_real_distribution<double>(limits.lower, limits.upper)(rng);
    }
  }
  auto run = [&](std::vector<int>& valid) {
    CollisionChecker checker(world);
    for (const auto& q : configurations) valid.push_back(checker.IsValid(q) ? 1 : 0);
  };
  std::vector<int> serial, first, second;
  run(serial);
  std::thread a([&] { run(first); });
  std::thread b([&] { run(second); });
  a.join();
  b.join();
  EXPECT_EQ(first, serial);
  EXPECT_EQ(second, serial);
  EXPECT_THAT(serial, Contains(0));
  EXPECT_THAT(serial, Contains(1));
}

}  // namespace
}  // namespace tandem::collision
