#include "core/robot/ur_ik.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/robot/kinematics.h"
#include "tests/core/robot/robot_test_util.h"
#include "tests/common/value_of.h"

namespace tandem::robot {
namespace {

using ::testing::HasSubstr;
using testing::LoadCellRobot;
using testing::OrientationError;
using testing::PositionError;

constexpr double kPi = std::numbers::pi;

// The UR5 as the ROS-Industrial ur_description draws it (its own link frames: base_link turned by pi about
// z from the DH base, y-axis joints, lateral offsets 0.13585 / -0.1197 / 0.093 instead of d4), to show that
// the DH model is recovered from any URDF of the same arm.
constexpr char kRosStyleUr5[] = R"(<robot name="ur5_ros">
  <link name="base_link"/>
  <joint name="shoulder_pan_joint" type="revolute"><parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.089159"/><axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="1" velocity="3"/>
  </joint>
  <link name="shoulder_link"/>
  <joint name="shoulder_lift_joint" type="revolute"><parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="1" velocity="3"/>
  </joint>
  <link name="upper_arm_link"/>
  <joint name="elbow_joint" type="revolute"><parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425"/><axis xyz="0 1 0"/><limit lower="-3.1416" upper="3.1416" effort="1" velocity="3"/>
  </joint>
  <link name="forearm_link"/>
  <joint name="wrist_1_joint" type="revolute"><parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="1" velocity="3"/>
  </joint>
  <link name="wrist_1_link"/>
  <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.093 0"/><axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="1" velocity="3"/>
  </joint>
  <link name="wrist_2_link"/>
  <joint name="wrist_3_joint" type="revolute"><parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465"/><axis xyz="0 1 0"/><limit lower="-6.2832" upper="6.2832" effort="1" velocity="3"/>
  </joint>
  <link name="wrist_3_link"/>
  <joint name="ee_fixed_joint" type="fixed"><parent link="wrist_3_link"/><child link="ee_link"/>
    <origin xyz="0 0.0823 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="ee_link"/>
</robot>)";

// The arm part of the cell robot: base_link to the tcp.
RobotModel CellArm() { return LoadCellRobot(ChainSpec{"base_link", "tcp"}); }

UrIk CreateOrDie(const RobotModel& model) {
  return ValueOf(UrIk::Create(model), "UrIk::Create");
}

UrJointVector RandomArmConfiguration(const UrIk& ur, std::mt19937& rng) {
  UrJointVector q;
  for (int i = 0; i < 6; ++i) {
    q[i] = std::uniform_real_distribution<double>(ur.joints()[i].limits.lower, ur.joints()[i].limits.upper)(rng);
  }
  return q;
}

double MaxDifference(const UrJointVector& a, const UrJointVector& b) {
  double difference = 0.0;
  for (int i = 0; i < 6; ++i) difference = std::max(difference, std::abs(a[i] - b[i]));
  return difference;
}

// At a singularity joint values are determined only to about the square root of the rounding error (e.g.
// q3 = acos(1 - 1e-16) = 1.5e-8), amplified by the arm's geometry; the tests there compare to 1e-5.
constexpr double kSingularRecovery = 1e-5;

bool Contains(const std::vector<UrJointVector>& solutions, const UrJointVector& q, double tolerance) {
  return std::any_of(solutions.begin(), solutions.end(),
                     [&](const UrJointVector& s) { return MaxDifference(s, q) < tolerance; });
}

// Every solution reaches `pose` by the URDF's own forward kinematics (not the DH model the solver uses)
// and lies within the limits.
void ExpectAllReach(const Kinematics& urdf, const UrIk& ur, const std::vector<UrJointVector>& solutions,
                    const Eigen::Isometry3d& pose) {
  for (const UrJointVector& q : solutions) {
    const Eigen::Isometry3d reached = urdf.TipPose(q);
    ASSERT_LE(PositionError(reached, pose), 1e-6);
    ASSERT_LE(OrientationError(reached, pose), 1e-6);
    ASSERT_TRUE(WithinLimits(ur.joints(), q));
  }
}

TEST(UrGeometryTest, RecoversThePublishedDhFromTheCellUrdf) {
  // With the flange as tip the fit gives the UR5 DH exactly, no base or tool offset and URDF angles = DH
  // angles, because data/robot/ur5_track.urdf is drawn in the DH frames.
  absl::StatusOr<UrGeometry> geometry = FindUrGeometry(LoadCellRobot(ChainSpec{"", "tool0"}));
  ASSERT_TRUE(geometry.ok()) << geometry.status();
  EXPECT_EQ(geometry->first_joint, 1);  // the track comes first
  EXPECT_NEAR(geometry->dh.d1, 0.089159, 1e-12);
  EXPECT_NEAR(geometry->dh.a2, -0.425, 1e-12);
  EXPECT_NEAR(geometry->dh.a3, -0.39225, 1e-12);
  EXPECT_NEAR(geometry->dh.d4, 0.10915, 1e-12);
  EXPECT_NEAR(geometry->dh.d5, 0.09465, 1e-12);
  EXPECT_NEAR(geometry->dh.d6, 0.0823, 1e-12);
  EXPECT_TRUE(geometry->base.isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  EXPECT_TRUE(geometry->tool.isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(geometry->sign[i], 1.0);
    EXPECT_NEAR(geometry->offset[i], 0.0, 1e-12);
  }
  // With the tcp as tip, d6 reaches the tcp's foot on the wrist 3 axis.
  absl::StatusOr<UrGeometry> to_tcp = FindUrGeometry(LoadCellRobot());
  ASSERT_TRUE(to_tcp.ok()) << to_tcp.status();
  EXPECT_NEAR(to_tcp->dh.d6, 0.0823 + 0.15, 1e-12);
}

TEST(UrGeometryTest, RecoversTheDhFromARosStyleUrdf) {
  absl::StatusOr<RobotModel> model = RobotModel::FromUrdfString(kRosStyleUr5, ChainSpec{"", "ee_link"});
  ASSERT_TRUE(model.ok()) << model.status();
  absl::StatusOr<UrGeometry> geometry = FindUrGeometry(*model);
  ASSERT_TRUE(geometry.ok()) << geometry.status();
  EXPECT_NEAR(geometry->dh.d1, 0.089159, 1e-12);
  EXPECT_NEAR(geometry->dh.a2, -0.425, 1e-12);
  EXPECT_NEAR(geometry->dh.a3, -0.39225, 1e-12);
  EXPECT_NEAR(geometry->dh.d4, 0.10915, 1e-12);
  EXPECT_NEAR(geometry->dh.d5, 0.09465, 1e-12);
  EXPECT_NEAR(geometry->dh.d6, 0.0823, 1e-12);
  // ur_description's base_link is the DH base turned by pi about z.
  EXPECT_TRUE(
      geometry->base.linear().isApprox(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-12));
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(std::remainder(geometry->offset[i], 2 * kPi), 0.0, 1e-12) << i;

  const UrIk ur = CreateOrDie(*model);
  const Kinematics urdf(*model);
  std::mt19937 rng(5);
  for (int sample = 0; sample < 500; ++sample) {
    const UrJointVector q = RandomArmConfiguration(ur, rng);
    const Eigen::Isometry3d pose = urdf.TipPose(q);
    const UrIkResult result = ur.Solve(pose);
    ExpectAllReach(urdf, ur, result.solutions, pose);
    EXPECT_TRUE(Contains(result.solutions, q, 1e-6));
  }
}

TEST(UrGeometryTest, RejectsArmsThatAreNotUr) {
  const auto message = [](const absl::StatusOr<RobotModel>& model) {
    if (!model.ok()) return "the model did not load: " + model.status().ToString();
    const absl::Status status = FindUrGeometry(*model).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
    return std::string(status.message());
  };
  // Shoulder lift axis tilted out of the plane normal to the pan axis.
  EXPECT_THAT(message(RobotModel::FromUrdfString(
                  testing::Replace(kRosStyleUr5, R"(<axis xyz="0 1 0"/>)", R"(<axis xyz="0.1 1 0"/>)"),
                  ChainSpec{"", "ee_link"})),
              HasSubstr("joints 'shoulder_pan_joint' and 'shoulder_lift_joint': axes must be perpendicular, are "
                        "0.09966865249116204 rad off"));
  // Shoulder lift axis still horizontal but turned about the vertical: it passes beside the pan axis.
  EXPECT_THAT(message(RobotModel::FromUrdfString(
                  testing::Replace(kRosStyleUr5, R"(<axis xyz="0 1 0"/>)", R"(<axis xyz="0 1 0.1"/>)"),
                  ChainSpec{"", "ee_link"})),
              HasSubstr("axes must intersect, miss each other by 0.013517580229002702 m"));
  // The cell URDF with pi/2 rounded to 1.5708: the axes tilt by 4e-6 rad, which only the FK check sees.
  EXPECT_THAT(message(RobotModel::FromUrdfString(testing::CellUrdfWithRoundedAngles())),
              HasSubstr("are angles rounded, e.g. rpy=\"1.5708\""));
  // Too short a chain.
  EXPECT_THAT(message(LoadCellRobot(ChainSpec{"shoulder_link", "tcp"})), HasSubstr("the chain has 5 joints"));
}

TEST(UrIkTest, RoundTripOnRandomConfigurations) {
  // 10,000 configurations drawn within the limits: every solution reaches the pose (checked with the URDF's
  // FK), the set contains the drawn configuration itself, and no posture appears twice.
  const RobotModel model = CellArm();
  const UrIk ur = CreateOrDie(model);
  const Kinematics urdf(model);
  std::mt19937 rng(20240601);
  size_t most = 0;
  for (int sample = 0; sample < 10000; ++sample) {
    const UrJointVector q = RandomArmConfiguration(ur, rng);
    const Eigen::Isometry3d pose = urdf.TipPose(q);
    const UrIkResult result = ur.Solve(pose);
    ExpectAllReach(urdf, ur, result.solutions, pose);
    ASSERT_TRUE(Contains(result.solutions, q, 1e-6)) << "sample " << sample;
    ASSERT_TRUE(std::is_sorted(result.solutions.begin(), result.solutions.end()));
    ASSERT_EQ(std::adjacent_find(result.solutions.begin(), result.solutions.end()), result.solutions.end());
    most = std::max(most, result.solutions.size());
  }
  EXPECT_EQ(most, 8u * 32u);  // 8 postures, 2 copies on each of the five +-2 pi joints
}

TEST(UrIkTest, NearestCopiesGiveOnePerPosture) {
  const RobotModel model = CellArm();
  const UrIk ur = CreateOrDie(model);
  const Kinematics urdf(model);
  std::mt19937 rng(3);
  for (int sample = 0; sample < 200; ++sample) {
    const UrJointVector q = RandomArmConfiguration(ur, rng);
    const Eigen::Isometry3d pose = urdf.TipPose(q);
    UrIkOptions options;
    options.turn_copies = TurnCopies::kNearest;
    options.seed = q;
    const UrIkResult result = ur.Solve(pose, options);
    ExpectAllReach(urdf, ur, result.solutions, pose);
    EXPECT_LE(result.solutions.size(), 8u);
    EXPECT_TRUE(Contains(result.solutions, q, 1e-6));
  }
}

TEST(UrIkTest, PosesOutOfReachHaveNoSolution) {
  const UrIk ur = CreateOrDie(CellArm());
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 1.2, 0.3, 0.2;  // the arm reaches about 0.95 m to the wrist
  EXPECT_TRUE(ur.Solve(far).solutions.empty());
  // The wrist point 0.05 m from the base axis, inside the cylinder of radius d4 the wrist can never enter.
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();
  inside.translation() << 0.05, 0.0, 0.4 + 0.2323;  // tool pointing up: the wrist point is d6 below the tcp
  EXPECT_TRUE(ur.Solve(inside).solutions.empty());
  // The wrist point (where wrists 2 and 3 cross) reaches at most |a2| + |a3| + d5 from the shoulder in the
  // arm plane: arm stretched along -x and q4 = -pi/2 turning wrist 2 outwards. That pose is reachable; the
  // same tool orientation 1 mm further out is not, in any posture.
  const Eigen::Isometry3d stretched = ur.Forward({0, 0, 0, -kPi / 2, 0.7, 0.3});
  EXPECT_FALSE(ur.Solve(stretched).solutions.empty());
  Eigen::Isometry3d beyond = stretched;
  beyond.translation().x() -= 0.001;
  EXPECT_TRUE(ur.Solve(beyond).solutions.empty());
}

TEST(UrIkTest, WristSingularityKeepsTheSeedsQ6) {
  // q5 = 0: wrist 3 parallel to the shoulder, elbow and wrist 1; q6 free as long as the arm reaches the
  // wrist 1 centre it implies. The seed's q6 is kept; without a seed, q6 = 0 or the nearest that works.
  const RobotModel model = CellArm();
  const UrIk ur = CreateOrDie(model);
  const Kinematics urdf(model);
  std::mt19937 rng(4);
  for (int sample = 0; sample < 100; ++sample) {
    UrJointVector q = RandomArmConfiguration(ur, rng);
    q[4] = 0.0;
    const Eigen::Isometry3d pose = urdf.TipPose(q);
    const UrIkResult unseeded = ur.Solve(pose);
    ASSERT_FALSE(unseeded.solutions.empty());
    EXPECT_TRUE(unseeded.singular.wrist);
    ExpectAllReach(urdf, ur, unseeded.solutions, pose);
    UrIkOptions seeded;
    seeded.seed = q;
    const UrIkResult result = ur.Solve(pose, seeded);
    ExpectAllReach(urdf, ur, result.solutions, pose);
    EXPECT_TRUE(Contains(result.solutions, q, kSingularRecovery));
    for (const UrJointVector& s : result.solutions) {
      if (std::abs(std::sin(s[4])) < 1e-9) {
        EXPECT_NEAR(std::remainder(s[5] - q[5], 2 * kPi), 0.0, 1e-12);
      }
    }
  }
}

TEST(UrIkTest, ShoulderSingularityGivesOnlyValidSolutions) {
  // The wrist point in the plane of the base and shoulder axes: its component along x1,
  // a2 cos q2 + a3 cos(q2 + q3) + d5 sin(q2 + q3 + q4), is zero. q2 = -pi/4 and q2 + q3 + q4 = 0 need
  // cos(q2 + q3) = -a2 cos(q2) / a3.
  const RobotModel model = CellArm();
  const UrIk ur = CreateOrDie(model);
  const Kinematics urdf(model);
  std::mt19937 rng(6);
  const double q2 = -kPi / 4;
  const double q23 = -std::acos(-(-0.425) * std::cos(q2) / (-0.39225));
  for (int sample = 0; sample < 100; ++sample) {
    UrJointVector q = RandomArmConfiguration(ur, rng);
    q[1] = q2;
    q[2] = q23 - q2;
    q[3] = -q23;
    const Eigen::Isometry3d pose = urdf.TipPose(q);
    UrIkOptions options;
    options.seed = q;
    const UrIkResult result = ur.Solve(pose, options);
    EXPECT_TRUE(result.singular.shoulder);
    ExpectAllReach(urdf, ur, result.solutions, pose);
    EXPECT_TRUE(Contains(result.solutions, q, kSingularRecovery));
  }
}

TEST(UrIkTest, StretchedElbowGivesOnlyValidSolutions) {
  const RobotModel model = CellArm();
  const UrIk ur = CreateOrDie(model);
  const Kinematics urdf(model);
  std::mt19937 rng(7);
  for (int sample = 0; sample < 100; ++sample) {
    UrJointVector q = RandomArmConfiguration(ur, rng);
    q[2] = 0.0;
    const Eigen::Isometry3d pose = urdf.TipPose(q);
    const UrIkResult result = ur.Solve(pose);
    EXPECT_TRUE(result.singular.elbow);
    ExpectAllReach(urdf, ur, result.solutions, pose);
    EXPECT_TRUE(Contains(result.solutions, q, kSingularRecovery));
  }
}

TEST(UrIkTest, AllSingularitiesAtOnce) {
  // Arm straight up with the wrist flat: q3 = 0, q5 = 0 and the wrist point over the base axis plane.
  const RobotModel model = CellArm();
  const UrIk ur = CreateOrDie(model);
  const Kinematics urdf(model);
  const UrJointVector q = {0.3, -kPi / 2, 0, kPi / 2, 0, 0.4};
  const Eigen::Isometry3d pose = urdf.TipPose(q);
  UrIkOptions options;
  options.seed = q;
  const UrIkResult result = ur.Solve(pose, options);
  EXPECT_TRUE(result.singular.wrist && result.singular.shoulder && result.singular.elbow);
  ExpectAllReach(urdf, ur, result.solutions, pose);
  EXPECT_TRUE(Contains(result.solutions, q, kSingularRecovery));
}

}  // namespace
}  // namespace tandem::robot
