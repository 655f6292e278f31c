// The safety margin of CollisionChecker and the motion bound that makes MotionValidator keep it along a
// whole segment, checked against exact distance queries at a much finer resolution.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "core/collision/collision_checker.h"
#include "core/collision/motion_validator.h"
#include "core/robot/kinematics.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::collision {
namespace {

using ::testing::HasSubstr;

const Eigen::Vector3d kAboveTable(0, 0.45, 0.95);
constexpr double kFingertipsBelowTcp = 0.015;
constexpr SafetyMargin kOneCentimetre{.margin_m = 0.01, .sweep_allowance_m = 0.005};

std::shared_ptr<const CollisionWorld> MakeWorld(const model::Scene& scene) {
  auto world = CollisionWorld::Create(testing::Robot(), scene, testing::SampledAcm());
  if (!world.ok()) throw std::runtime_error(std::string(world.status().message()));
  return *world;
}

// The cell with a plate whose top lies `gap` below the fingertips of TcpDownAt(kAboveTable).
model::Scene CellWithPlate(double gap) {
  model::Scene scene = testing::Cell();
  const double top = kAboveTable.z() - kFingertipsBelowTcp - gap;
  scene.obstacles.push_back({"plate", model::Box{{0.3, 0.3, 0.02}}, {{0, kAboveTable.y(), top - 0.01}, {}}});
  return scene;
}

std::vector<double> Interpolate(const std::vector<double>& q0, const std::vector<double>& q1, double t) {
  std::vector<double> q(q0.size());
  for (size_t i = 0; i < q.size(); ++i) q[i] = q0[i] + t * (q1[i] - q0[i]);
  return q;
}

TEST(SafetyMargin, APaddedCheckerRejectsWhatComesCloserThanThePadding) {
  const std::vector<double> q = testing::TcpDownAt(kAboveTable);
  for (const double gap : {0.005, 0.012, 0.02}) {
    const auto world = MakeWorld(CellWithPlate(gap));
    CollisionChecker exact(world);
    CollisionChecker padded(world, kOneCentimetre);  // padding 1.5 cm
    EXPECT_TRUE(exact.IsValid(q)) << gap;
    EXPECT_EQ(padded.IsValid(q), gap > kOneCentimetre.padding_m()) << gap;
    // Distances stay exact: they measure the margin.
    EXPECT_NEAR(padded.Distance(q).environment.distance, gap, 1e-4);
  }
}

TEST(SafetyMargin, AMarginExemptEntityIsOnlyNotTouched) {
  const std::vector<double> q = testing::TcpDownAt(kAboveTable);
  CollisionChecker near(MakeWorld(CellWithPlate(0.002)), kOneCentimetre);
  EXPECT_FALSE(near.IsValid(q));
  const std::vector<std::string> plate = {"plate"};
  ASSERT_TRUE(near.SetMarginExempt(plate).ok());
  EXPECT_TRUE(near.IsValid(q));
  ASSERT_TRUE(near.SetMarginExempt({}).ok());
  EXPECT_FALSE(near.IsValid(q));

  CollisionChecker touching(MakeWorld(CellWithPlate(-0.002)), kOneCentimetre);
  ASSERT_TRUE(touching.SetMarginExempt(plate).ok());
  EXPECT_FALSE(touching.IsValid(q));  // exempt from the margin, not from collision
}

TEST(SafetyMargin, TheHumanGetsTheMarginToo) {
  const std::vector<double> q = testing::TcpDownAt(kAboveTable);
  CollisionChecker checker(MakeWorld(testing::Cell()), kOneCentimetre);
  // A hand beside the gripper, 1.2 cm from its closest point.
  const HumanCapsule hand{"hand", Eigen::Isometry3d(Eigen::Translation3d(kAboveTable + Eigen::Vector3d(0.3, 0, 0))), 0.04, 0.0};
  ASSERT_TRUE(checker.SetHumanCapsules({&hand, 1}).ok());
  const double distance = checker.Distance(q).human.distance;
  ASSERT_LT(distance, 0.3);
  // Inside the padding it is rejected; beyond sqrt(3) times the padding (how far a grown box reaches at
  // its corners) it is not.
  for (const double gap : {0.008, 0.03}) {
    // Moved along the line of the nearest points until the gap is as asked.
    HumanCapsule moved = hand;
    for (int step = 0; step < 20; ++step) {
      ASSERT_TRUE(checker.SetHumanCapsules({&moved, 1}).ok());
      const Clearance c = checker.Distance(q).human;
      if (std::abs(c.distance - gap) < 1e-5) break;
      moved.pose.translation() += (c.robot_point - c.other_point).normalized() * (c.distance - gap);
    }
    ASSERT_NEAR(checker.Distance(q).human.distance, gap, 1e-5);
    EXPECT_EQ(checker.IsValid(q), gap > kOneCentimetre.padding_m()) << gap;
  }
}

TEST(SafetyMargin, ACarriedCubeCountsFullSizePlusThePaddingAndTouchesWhatIsExempt) {
  // The cube held at the tcp rests on the table: its bottom at the table top.
  const std::vector<double> q = testing::TcpDownAt({0.1, 0.45, 0.775});
  CollisionChecker checker(MakeWorld(testing::Cell()), kOneCentimetre);
  ASSERT_TRUE(checker.Attach({"cube", model::Box{{0.05, 0.05, 0.05}}, "", Eigen::Isometry3d::Identity()}).ok());
  EXPECT_FALSE(checker.IsValid(q));
  const std::vector<std::string> table = {"table"};
  ASSERT_TRUE(checker.SetMarginExempt(table).ok());
  EXPECT_TRUE(checker.IsValid(q));  // in contact, by kCarriedContactTolerance
  // 1 cm up, the padded full-size cube still reaches the table; 2 cm up it does not.
  ASSERT_TRUE(checker.SetMarginExempt({}).ok());
  EXPECT_FALSE(checker.IsValid(testing::TcpDownAt({0.1, 0.45, 0.785})));
  EXPECT_TRUE(checker.IsValid(testing::TcpDownAt({0.1, 0.45, 0.795})));
}

TEST(SafetyMargin, RejectsNamesOutsideTheSceneAndValuesOutOfRange) {
  CollisionChecker checker(MakeWorld(testing::Cell()), kOneCentimetre);
  const std::vector<std::string> unknown = {"table", "shelf"};
  const absl::Status status = checker.SetMarginExempt(unknown);
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(status.message(), HasSubstr("\"shelf\""));
  EXPECT_TRUE(ValidateSafetyMargin(kOneCentimetre).ok());
  const absl::Status negative = ValidateSafetyMargin({.margin_m = -0.01});
  EXPECT_EQ(negative.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(negative.message(), HasSubstr("safety margin: -0.01"));
  EXPECT_THAT(ValidateSafetyMargin({.margin_m = 0.01, .sweep_allowance_m = 1.0}).message(), HasSubstr("sweep allowance: 1"));
}

// Every point of the robot's geometry moves at most SweepBound along a segment: checked on the corners of
// the boxes and the centres of all primitives, and on a carried cube's corners, for random segments.
TEST(SweepBound, BoundsHowFarAnyPointOfTheRobotAndItsLoadMoves) {
  const robot::RobotModel& robot = testing::Robot();
  const robot::Kinematics kinematics(robot);
  CollisionChecker checker(MakeWorld(testing::Cell()));
  ASSERT_TRUE(checker.Attach({"cube", model::Box{{0.05, 0.05, 0.05}}, "", Eigen::Isometry3d::Identity()}).ok());
  // Points in body frames: primitive centres and box corners, the carried cube's corners.
  std::vector<std::pair<int, Eigen::Vector3d>> points;
  for (const robot::Link& link : robot.links()) {
    for (const robot::CollisionPrimitive& primitive : link.collisions) {
      const Eigen::Isometry3d pose = link.pose_in_body * primitive.pose;
      points.push_back({link.body, pose.translation()});
      if (const auto* box = std::get_if<model::Box>(&primitive.shape)) {
        for (int corner = 0; corner < 8; ++corner) {
          const Eigen::Vector3d sign(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
          points.push_back({link.body, pose * sign.cwiseProduct(Eigen::Vector3d(box->size.x, box->size.y, box->size.z) / 2)});
        }
      }
    }
  }
  const robot::Link& tip = robot.links()[robot.tip_link_index()];
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d sign(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
    points.push_back({tip.body, tip.pose_in_body * (0.025 * sign)});
  }
  std::mt19937 random(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<Eigen::Isometry3d> poses0(robot.num_bodies()), poses1(robot.num_bodies());
  double tightest = 0.0;  // the largest ratio of a measured displacement to the bound
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<double> q0 = testing::kHome, q1 = testing::kHome;
    for (size_t j = 0; j < q0.size(); ++j) {
      q0[j] += uniform(random);
      q1[j] = q0[j] + 0.3 * uniform(random);
    }
    const double bound = checker.SweepBound(q0, q1);
    for (int k = 0; k <= 20; ++k) {
      kinematics.BodyPoses(q0, poses0);
      kinematics.BodyPoses(Interpolate(q0, q1, k / 20.0), poses1);
      for (const auto& [body, point] : points) {
        const double moved = (poses1[body] * point - poses0[body] * point).norm();
        EXPECT_LE(moved, bound + 1e-12) << "trial " << trial;
        tightest = std::max(tightest, moved / bound);
      }
    }
  }
  EXPECT_GT(tightest, 0.2);  // a bound, not a figure far beyond any motion
}

// A validator over a padded checker passes only segments that keep the margin everywhere, which a
// distance query at 1/200 of the segment confirms; a coarse resolution does not loosen that.
TEST(SweepBound, APassedSegmentKeepsTheMarginBetweenItsCheckedStates) {
  model::Scene scene = testing::Cell();
  // A post the gripper passes as the track and the arm move.
  scene.obstacles.push_back({"post", model::Box{{0.04, 0.04, 0.3}}, {{0.1, kAboveTable.y() + 0.1, kAboveTable.z()}, {}}});
  const auto world = MakeWorld(scene);
  CollisionChecker checker(world, kOneCentimetre);
  CollisionChecker measure(world);
  MotionValidator validator(checker, {.resolution = 0.5});  // as coarse as a resolution gets
  std::mt19937 random(11);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const std::vector<double> centre = testing::TcpDownAt(kAboveTable);
  int passed = 0, rejected = 0;
  double least = 1.0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> q0 = centre, q1 = centre;
    q0[0] = -0.3 + 0.1 * uniform(random);
    q1[0] = 0.4 + 0.1 * uniform(random);
    for (size_t j = 1; j < q0.size(); ++j) {
      q0[j] += 0.15 * uniform(random);
      q1[j] += 0.15 * uniform(random);
    }
    if (!validator.Check(q0, q1).valid) {
      ++rejected;
      continue;
    }
    ++passed;
    for (int k = 0; k <= 200; ++k) {
      const double distance = measure.Distance(Interpolate(q0, q1, k / 200.0), 0.1).environment.distance;
      least = std::min(least, distance);
      EXPECT_GE(distance, kOneCentimetre.margin_m) << "trial " << trial << " at " << k / 200.0;
    }
  }
  EXPECT_GT(passed, 10);
  EXPECT_GT(rejected, 10);
  EXPECT_LT(least, 0.05);  // some passed segments came close to the post
}

}  // namespace
}  // namespace tandem::collision
