#include "core/action/human_posture.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/collision/collision_world.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action {
namespace {

// The human of data/README.md: at (0, 1.25, 0), facing the robot (-y).
model::HumanState Human() {
  model::HumanState human;
  human.pose.position = {0, 1.25, 0};
  human.pose.orientation = {0, 0, -std::sqrt(0.5), std::sqrt(0.5)};
  return human;
}

std::map<std::string, collision::HumanCapsule> ByName(const std::vector<collision::HumanCapsule>& capsules) {
  std::map<std::string, collision::HumanCapsule> named;
  for (const auto& c : capsules) named[c.name] = c;
  return named;
}

Eigen::Vector3d End(const collision::HumanCapsule& c, double sign) {
  return c.pose * Eigen::Vector3d(0, 0, sign * 0.5 * c.length);
}

// Distance from a point to the table's box (data/README.md: x [-0.9, 0.9], y [0.15, 0.95], z [0, 0.75]).
double DistanceToTable(const Eigen::Vector3d& p) {
  const Eigen::Vector3d lo(-0.9, 0.15, 0.0), hi(0.9, 0.95, 0.75);
  return (p - p.cwiseMax(lo).cwiseMin(hi)).norm();
}

// Capsule-box distance minus the radius, by dense sampling of the segment (1 mm steps at most).
double TableClearance(const collision::HumanCapsule& c) {
  const int steps = std::max(1, static_cast<int>(c.length / 0.001));
  double best = 1e9;
  for (int i = 0; i <= steps; ++i) {
    const double t = -0.5 * c.length + c.length * i / steps;
    best = std::min(best, DistanceToTable(c.pose * Eigen::Vector3d(0, 0, t)));
  }
  return best - c.radius;
}

TEST(HumanPostureTest, NamesAllCapsules) {
  const auto named = ByName(HumanPosture(Human()));
  for (const char* name : {"torso", "head", "right_upper_arm", "right_forearm", "right_hand", "left_upper_arm",
                           "left_forearm", "left_hand"}) {
    EXPECT_TRUE(named.count(name)) << name;
  }
  EXPECT_EQ(named.size(), 8u);
}

TEST(HumanPostureTest, HandReachesATargetOnTheTableWithoutPenetratingIt) {
  // A white cube's centre of the supply row (y 0.86), to the human's right.
  const Eigen::Vector3d target(-0.15, 0.86, 0.775);
  const auto capsules = HumanPosture(Human(), ReachTarget{target, Arm::kRight});
  const auto named = ByName(capsules);
  const collision::HumanCapsule& hand = named.at("right_hand");
  EXPECT_LT((End(hand, +1) - target).norm(), 0.01);
  // Segments are continuous: the forearm ends where the hand starts.
  EXPECT_LT((End(named.at("right_forearm"), +1) - End(hand, -1)).norm(), 1e-9);
  for (const auto& c : capsules) EXPECT_GE(TableClearance(c), -1e-6) << c.name;
  EXPECT_NEAR(named.at("right_upper_arm").length, 0.30, 1e-9);
  EXPECT_NEAR(named.at("right_forearm").length, 0.27, 1e-9);
  EXPECT_NEAR(hand.length, 0.08, 1e-9);
}

TEST(HumanPostureTest, UnreachableTargetIsApproachedAlongTheLine) {
  const Eigen::Vector3d target(0.0, 0.3, 0.9);  // near the robot's side of the table
  const auto named = ByName(HumanPosture(Human(), ReachTarget{target, Arm::kLeft}));
  const collision::HumanCapsule& upper = named.at("left_upper_arm");
  const Eigen::Vector3d shoulder = End(upper, -1);
  const Eigen::Vector3d hand_end = End(named.at("left_hand"), +1);
  EXPECT_NEAR((hand_end - shoulder).norm(), 0.65, 1e-9);  // stretched
  const Eigen::Vector3d direction = (target - shoulder).normalized();
  EXPECT_LT(((hand_end - shoulder) - 0.65 * direction).norm(), 1e-9);  // on the line towards the target
  // Leaned fully forward: the torso's axis 20 deg off the vertical.
  const Eigen::Vector3d axis = named.at("torso").pose.linear().col(2);
  EXPECT_NEAR(std::acos(axis.z()), 20.0 * M_PI / 180.0, 1e-9);
  // The right arm hangs straight down.
  const collision::HumanCapsule& right_hand = named.at("right_hand");
  EXPECT_NEAR(right_hand.pose.linear().col(2).z(), -1.0, 1e-9);
}

TEST(HumanPostureTest, NearTargetNeedsNoLean) {
  const auto capsules = HumanPosture(Human(), ReachTarget{Eigen::Vector3d(-0.2, 1.0, 1.2), Arm::kRight});
  const auto named = ByName(capsules);
  EXPECT_NEAR(named.at("torso").pose.linear().col(2).z(), 1.0, 1e-9);
  EXPECT_LT((End(named.at("right_hand"), +1) - Eigen::Vector3d(-0.2, 1.0, 1.2)).norm(), 0.01);
}

TEST(HumanPostureTest, ReachForTakesTheArmOnTheTargetsSide) {
  // The human faces -y: its right hand is towards -x.
  EXPECT_EQ(ReachFor(Human(), {-0.15, 0.86, 0.775}).arm, Arm::kRight);
  EXPECT_EQ(ReachFor(Human(), {0.15, 0.86, 0.775}).arm, Arm::kLeft);
  EXPECT_EQ(ReachFor(Human(), {0.15, 0.86, 0.775}).point, Eigen::Vector3d(0.15, 0.86, 0.775));
}

TEST(HumanPostureTest, ReachStopsShortOfTheRobotInItsWay) {
  // The robot's tool right above the point the human reaches for.
  const Eigen::Vector3d target(0.0, 0.75, 0.80);
  const std::vector<double> q = collision::testing::TcpDownAt({0.0, 0.75, 0.85});
  auto world = collision::CollisionWorld::Create(collision::testing::Robot(), collision::testing::Cell(),
                                                 collision::testing::SampledAcm());
  ASSERT_TRUE(world.ok()) << world.status();
  collision::CollisionChecker checker(*world);
  const ReachTarget reach{target, Arm::kRight};
  ASSERT_TRUE(checker.SetHumanCapsules(HumanPosture(Human(), reach)).ok());
  ASSERT_FALSE(checker.IsValid(q)) << "the full reach must touch the robot for this test";

  const auto posture = HumanPostureClearOf(Human(), reach, checker, q);
  EXPECT_TRUE(checker.IsValid(q));
  const Eigen::Vector3d hand = End(ByName(posture).at("right_hand"), +1);
  EXPECT_GT((hand - target).norm(), 0.01) << "the hand stopped short";
  // Without the robot in the way, the reach is the full one.
  const std::vector<double> away = collision::testing::TcpDownAt({0.6, 0.3, 1.0});
  const auto full = HumanPostureClearOf(Human(), reach, checker, away);
  EXPECT_LT((End(ByName(full).at("right_hand"), +1) - End(ByName(HumanPosture(Human(), reach)).at("right_hand"), +1)).norm(), 1e-12);
}

}  // namespace
}  // namespace tandem::action
