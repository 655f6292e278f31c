#include "core/collision/allowed_collision_matrix.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/collision/allowed_collision_sampling.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_world.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::collision {
namespace {

using ::testing::Contains;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::Pair;
using NamePair = std::pair<std::string, std::string>;

// 500 samples: the pairs these tests look at are in contact in every sample or in some, which few samples
// tell apart as well as many.
const AcmSamplingOptions kFewSamples{.num_samples = 500, .seed = 7};

model::Obstacle& FindObstacle(model::Scene& scene, const std::string& id) {
  for (model::Obstacle& obstacle : scene.obstacles) {
    if (obstacle.id == id) return obstacle;
  }
  throw std::runtime_error("no obstacle " + id);
}

// The obstacle `id` of `scene` with its box `factor` times larger about its centre.
model::Scene WithBoxScaled(model::Scene scene, const std::string& id, double factor) {
  model::Vector3& size = std::get<model::Box>(FindObstacle(scene, id).shape).size;
  size = {size.x * factor, size.y * factor, size.z * factor};
  return scene;
}

AllowedCollisionMatrix Acm(const model::Scene& scene, const AcmSamplingOptions& options = kFewSamples) {
  absl::StatusOr<AllowedCollisionMatrix> acm = ComputeAllowedCollisionMatrix(testing::Robot(), scene, options);
  if (!acm.ok()) throw std::runtime_error(std::string(acm.status().message()));
  return *std::move(acm);
}

// Every contact of the robot at the scene's stored configuration, checked in `scene` with `acm`.
std::vector<NamePair> StoredConfigurationContacts(const model::Scene& scene, const AllowedCollisionMatrix& acm) {
  EXPECT_EQ(scene.robot.joint_names, testing::Robot().joint_names());
  absl::StatusOr<std::shared_ptr<const CollisionWorld>> world = CollisionWorld::Create(testing::Robot(), scene, acm);
  if (!world.ok()) throw std::runtime_error(std::string(world.status().message()));
  CollisionChecker checker(*world);
  std::vector<NamePair> names;
  for (const Contact& c : checker.Contacts(scene.robot.positions)) names.emplace_back(c.robot.name, c.other.name);
  return names;
}

// The bodies with collision geometry, by the names the ACM uses.
std::vector<std::string> BodyNames() {
  const robot::RobotModel& robot = testing::Robot();
  std::vector<std::string> names;
  for (int body = 0; body < robot.num_bodies(); ++body) {
    bool has_geometry = false;
    for (const robot::Link& link : robot.links()) has_geometry |= link.body == body && !link.collisions.empty();
    if (has_geometry) names.push_back(robot.links()[robot.body_link(body)].name);
  }
  return names;
}

TEST(AllowedCollisionMatrix, PairsAreSymmetricAndKeepTheirReason) {
  AllowedCollisionMatrix acm;
  acm.Allow("wrist_1_link", "forearm_link", AllowedReason::kAdjacent);
  acm.Allow("carriage", "track", AllowedReason::kAlways);
  acm.Allow("track", "carriage", AllowedReason::kUser);  // replaces the reason
  EXPECT_TRUE(acm.IsAllowed("forearm_link", "wrist_1_link"));
  EXPECT_EQ(acm.Reason("carriage", "track"), AllowedReason::kUser);
  EXPECT_FALSE(acm.IsAllowed("carriage", "table"));
  EXPECT_EQ(acm.size(), 2);
  EXPECT_EQ(acm.entries()[0], (AllowedCollisionMatrix::Entry{"carriage", "track", AllowedReason::kUser}));
}

TEST(AllowedCollisionMatrix, TextRoundTrips) {
  AllowedCollisionMatrix acm;
  acm.Allow("shoulder_link", "carriage", AllowedReason::kAdjacent);
  acm.Allow("carriage", "table", AllowedReason::kNever);
  const std::string text = acm.ToText();
  EXPECT_THAT(text, HasSubstr("carriage shoulder_link adjacent\n"));
  const absl::StatusOr<AllowedCollisionMatrix> read = AllowedCollisionMatrix::FromText(text);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(*read, acm);
}

TEST(AllowedCollisionMatrix, FromTextNamesTheBadLine) {
  const auto status = AllowedCollisionMatrix::FromText("# header\n\na b never\na b sometimes\n").status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("line 4: \"a b sometimes\""));
  EXPECT_FALSE(AllowedCollisionMatrix::FromText("a b never extra\n").ok());
  EXPECT_FALSE(AllowedCollisionMatrix::FromText("a b\n").ok());
}

TEST(AllowedCollisionSampling, AllowsAdjacentMountedAndUnreachablePairs) {
  const AllowedCollisionMatrix& acm = testing::SampledAcm();
  const robot::RobotModel& robot = testing::Robot();
  for (int body = 2; body < robot.num_bodies(); ++body) {
    const std::string& parent = robot.links()[robot.body_link(body - 1)].name;
    const std::string& child = robot.links()[robot.body_link(body)].name;
    EXPECT_EQ(acm.Reason(parent, child), AllowedReason::kAdjacent) << parent << " " << child;
  }
  EXPECT_EQ(acm.Reason("carriage", "track"), AllowedReason::kAlways);  // rides inside it
  EXPECT_EQ(acm.Reason("carriage", "table"), AllowedReason::kNever);   // slides beside it
  // Pairs that do collide in reachable postures stay checked.
  EXPECT_FALSE(acm.IsAllowed("shoulder_link", "wrist_1_link"));
  EXPECT_FALSE(acm.IsAllowed("upper_arm_link", "table"));
  EXPECT_FALSE(acm.IsAllowed("wrist_3_link", "track"));
}

TEST(AllowedCollisionSampling, ATableTheRobotIsInsideIsACollision) {
  // Ten times larger, the table holds the whole robot in every sample; none of it may be allowed, the
  // carriage included, or a scene edit would hide the collision.
  const model::Scene scene = WithBoxScaled(testing::ShippedScene("mosaic-9"), "table", 10);
  const AllowedCollisionMatrix acm = Acm(scene);
  for (const std::string& body : BodyNames()) EXPECT_FALSE(acm.IsAllowed(body, "table")) << body;
  EXPECT_EQ(acm.Reason("carriage", "track"), AllowedReason::kAlways);
  const std::vector<NamePair> contacts = StoredConfigurationContacts(scene, acm);
  EXPECT_THAT(contacts, Contains(Pair("upper_arm_link", "table")));
  EXPECT_THAT(contacts, Contains(Pair("carriage", "table")));
}

TEST(AllowedCollisionSampling, ATrackTheArmIsInsideIsACollisionOfTheArm) {
  // The track is what the carriage rides in, whatever its size; the arm's links are checked against it.
  const model::Scene scene = WithBoxScaled(testing::ShippedScene("mosaic-9"), "track", 10);
  const AllowedCollisionMatrix acm = Acm(scene);
  EXPECT_EQ(acm.Reason("carriage", "track"), AllowedReason::kAlways);
  for (const std::string& body : BodyNames()) {
    if (body != "carriage") {
      EXPECT_FALSE(acm.IsAllowed(body, "track")) << body;
    }
  }
  EXPECT_THAT(StoredConfigurationContacts(scene, acm), Contains(Pair("shoulder_link", "track")));
}

TEST(AllowedCollisionSampling, ATableMovedOntoTheRailIsACollisionOfTheCarriage) {
  // The table moved 5 cm towards the rail overlaps the carriage by 2 cm at every track position but clears
  // the arm at home: only the carriage's contact shows the collision, so being always in contact with the
  // carriage does not make a fixture the track.
  model::Scene scene = testing::ShippedScene("mosaic-9");
  FindObstacle(scene, "table").pose.position.y -= 0.05;
  const AllowedCollisionMatrix acm = Acm(scene);
  EXPECT_FALSE(acm.IsAllowed("carriage", "table"));
  EXPECT_THAT(StoredConfigurationContacts(scene, acm), ElementsAre(Pair("carriage", "table")));
}

TEST(AllowedCollisionSampling, TheTrackIsNamedByTheOptionsNotByTheScene) {
  model::Scene scene = testing::Cell();
  FindObstacle(scene, "track").id = "rail";
  EXPECT_FALSE(Acm(scene).IsAllowed("carriage", "rail"));
  AcmSamplingOptions options = kFewSamples;
  options.track_fixture = "rail";
  EXPECT_EQ(Acm(scene, options).Reason("carriage", "rail"), AllowedReason::kAlways);
}

TEST(AllowedCollisionSampling, ShippedScenesAllowOnlyTheCarriageInTheTrackAndStartCollisionFree) {
  for (const std::string name : {"mosaic-4", "mosaic-9", "mosaic-16", "mosaic-50", "mosaic-50-cluttered",
                                 "mosaic-4-all-cubes", "mosaic-9-all-cubes", "mosaic-16-all-cubes"}) {
    SCOPED_TRACE(name);
    const model::Scene scene = testing::ShippedScene(name);
    const AllowedCollisionMatrix acm = Acm(scene, {.num_samples = 2000, .seed = 1});  // as the server samples
    for (const AllowedCollisionMatrix::Entry& entry : acm.entries()) {
      if (entry.reason != AllowedReason::kAlways) continue;
      const bool fixture = std::any_of(scene.obstacles.begin(), scene.obstacles.end(), [&](const model::Obstacle& o) {
        return o.id == entry.first || o.id == entry.second;
      });
      if (fixture) {
        EXPECT_EQ(NamePair(entry.first, entry.second), NamePair("carriage", "track"));
      }
    }
    EXPECT_THAT(StoredConfigurationContacts(scene, acm), IsEmpty());
  }
}

TEST(AllowedCollisionSampling, SameSeedSameMatrix) {
  const AcmSamplingOptions options{.num_samples = 300, .seed = 42};
  const auto first = ComputeAllowedCollisionMatrix(testing::Robot(), testing::Cell(), options);
  const auto second = ComputeAllowedCollisionMatrix(testing::Robot(), testing::Cell(), options);
  ASSERT_TRUE(first.ok()) << first.status();
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_EQ(*first, *second);
}

TEST(AllowedCollisionSampling, RejectsBadInput) {
  EXPECT_EQ(ComputeAllowedCollisionMatrix(testing::Robot(), testing::Cell(), {.num_samples = 0}).status().code(),
            absl::StatusCode::kInvalidArgument);
  model::Scene cell = testing::Cell();
  cell.obstacles[1].shape = std::monostate{};
  const auto status = ComputeAllowedCollisionMatrix(testing::Robot(), cell).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("obstacles[1].shape"));
}

}  // namespace
}  // namespace tandem::collision
