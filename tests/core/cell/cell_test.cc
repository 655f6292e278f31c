// The cell's behaviour models (core/cell): speed-and-separation monitoring, trajectory playback, the human's
// motion through a task, and a robot action's duration under monitoring beside the human.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/cell/human_motion.h"
#include "core/cell/separation_monitor.h"
#include "core/cell/duration_estimate.h"
#include "core/cell/trajectory_playback.h"
#include "core/model/eigen_pose.h"
#include "tests/common/value_of.h"

namespace tandem::cell {
namespace {

using ::testing::HasSubstr;


model::HumanState StandingHuman() {
  model::HumanState human;
  human.pose.position = {0.0, 1.25, 0.0};
  human.pose.orientation = {0.0, 0.0, -std::sqrt(0.5), std::sqrt(0.5)};  // facing -y, the robot
  return human;
}

model::Scene Cell() {
  model::Scene scene;
  scene.robot_base.position = {0.0, 0.0, 0.75};
  model::Obstacle table;
  table.id = "table";
  table.shape = model::Box{{1.8, 0.8, 0.75}};
  table.pose.position = {0.0, 0.55, 0.375};
  scene.obstacles.push_back(table);
  scene.human = StandingHuman();
  return scene;
}

std::vector<double> Home() { return {0.0, 0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0}; }

robot::RobotModel Robot() {
  const char* source = std::getenv("TANDEM_SOURCE_DIR");  // CTest sets it
  if (source == nullptr) throw std::runtime_error("TANDEM_SOURCE_DIR is not set (run the test through CTest)");
  return ValueOf(robot::RobotModel::FromUrdfFile(std::string(source) + "/data/robot/ur5_track.urdf"), "the cell's URDF");
}

// The robot standing still at `q` for `seconds`: how fast it gets through depends on the monitoring only.
TrajectoryPlayback Standing(const std::vector<double>& q, double seconds) {
  return ValueOf(TrajectoryPlayback::Create({{"wait", {0.0, seconds}, {q, q}}}), "TrajectoryPlayback::Create");
}

TEST(SeparationMonitor, FullSpeedFarALinearSlowdownAndAHoldAtTheProtectiveDistance) {
  const model::SeparationMonitoring options{0.05, 0.30, 0.1};
  EXPECT_EQ(SpeedScale(options, std::numeric_limits<double>::infinity()), 1.0);
  EXPECT_EQ(SpeedScale(options, 0.30), 1.0);
  EXPECT_NEAR(SpeedScale(options, 0.175), 0.55, 1e-12);
  EXPECT_NEAR(SpeedScale(options, 0.0501), 0.1, 1e-3);
  EXPECT_EQ(SpeedScale(options, 0.05), 0.0);
  EXPECT_EQ(SpeedScale(options, 0.0), 0.0);
  const auto refused = SeparationMonitor::Create(Robot(), Cell(), {0.2, 0.1, 0.1});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("slowdown_distance_m"));
}

TEST(TrajectoryPlayback, InterpolatesInTimeAcrossMovementsAndRefusesBadInput) {
  auto playback = TrajectoryPlayback::Create({{"a", {0.0, 2.0}, {{0.0, 0.0}, {2.0, 4.0}}}, {"b", {0.0, 1.0}, {{2.0, 4.0}, {3.0, 4.0}}}});
  ASSERT_TRUE(playback.ok()) << playback.status();
  EXPECT_DOUBLE_EQ(playback->duration_s(), 3.0);
  EXPECT_THAT(playback->PositionAt(1.0), ::testing::ElementsAre(1.0, 2.0));
  EXPECT_THAT(playback->PositionAt(2.5), ::testing::ElementsAre(2.5, 4.0));
  EXPECT_THAT(playback->PositionAt(9.0), ::testing::ElementsAre(3.0, 4.0));
  EXPECT_EQ(playback->MovementAt(0.5), "a");
  EXPECT_EQ(playback->MovementAt(2.5), "b");
  const auto backwards = TrajectoryPlayback::Create({{"a", {1.0, 0.5}, {{0.0}, {1.0}}}});
  ASSERT_FALSE(backwards.ok());
  EXPECT_THAT(std::string(backwards.status().message()), HasSubstr("movements[0] (a).times_s[1]: 0.5"));
  EXPECT_FALSE(TrajectoryPlayback::Create({}).ok());
  EXPECT_FALSE(TrajectoryPlayback::Create({{"a", {0.0, 1.0}, {{0.0}, {1.0, 2.0}}}}).ok());
}

TEST(HumanTaskMotion, ReachesTheCubeCarriesItToTheSlotAndComesBack) {
  const model::HumanState home = StandingHuman();
  const Eigen::Vector3d cube(0.2, 0.86, 0.775), slot(-0.06, 0.55, 0.775);
  const HumanTaskMotion motion(home, cube, slot, 10.0);
  const auto hand_end = [](const HumanSnapshot& snapshot, const Eigen::Vector3d& target) {
    double best = std::numeric_limits<double>::infinity();
    for (const collision::HumanCapsule& capsule : snapshot.capsules) {
      if (capsule.name.find("hand") == std::string::npos) continue;
      for (double side : {-0.5, 0.5}) {
        const Eigen::Vector3d end = capsule.pose * Eigen::Vector3d(0, 0, side * capsule.length);
        best = std::min(best, (end - target).norm());
      }
    }
    return best;
  };
  EXPECT_LT(hand_end(motion.At(3.5), cube), 0.02);   // grasping (30-40 % of the task)
  // Releasing (70-80 %): the slot lies a little beyond the stretched arm of a person at the table's edge.
  EXPECT_LT(hand_end(motion.At(7.5), slot), 0.10);
  // It stepped towards the cube and is back where it stood at the end.
  EXPECT_GT(motion.At(3.5).base.pose.position.x, home.pose.position.x + 0.1);
  EXPECT_NEAR(motion.At(10.0).base.pose.position.x, home.pose.position.x, 1e-9);
  EXPECT_NEAR(motion.At(10.0).base.pose.position.y, home.pose.position.y, 1e-9);
  EXPECT_EQ(motion.At(0.0).capsules.size(), IdleHuman(home).capsules.size());
}

TEST(SeparationMonitor, HoldsTheRobotRatherThanStepWithinTheProtectiveDistance) {
  const robot::RobotModel robot = Robot();
  auto monitor = SeparationMonitor::Create(robot, Cell(), {0.05, 0.30, 0.1});
  ASSERT_TRUE(monitor.ok()) << monitor.status();
  // The robot slides along its whole track past a person standing right beside it at the track's middle.
  std::vector<double> left = Home(), right = Home();
  left[0] = -0.7;
  right[0] = 0.7;
  auto playback = TrajectoryPlayback::Create({{"slide", {0.0, 4.0}, {left, right}}});
  ASSERT_TRUE(playback.ok());
  model::HumanState beside = StandingHuman();
  beside.pose.position = {0.0, 0.20, 0.0};
  const std::vector<collision::HumanCapsule> human = IdleHuman(beside).capsules;
  ASSERT_GT(monitor->Distance(left, human), 0.30) << "the robot starts within the monitored zone";
  std::vector<double> q = left;
  double progress = 0.0;
  int held = 0, slowed = 0;
  for (int i = 0; i < 400 && progress < playback->duration_s(); ++i) {
    const MonitoredStep step = monitor->Step(*playback, progress, q, human, 0.05);
    if (step.scale == 0.0) {
      ++held;
      EXPECT_EQ(step.q, q);
      continue;
    }
    if (step.scale < 1.0) ++slowed;
    EXPECT_GT(step.distance_m, 0.05) << "moved within the protective distance at progress " << step.progress_s;
    progress = step.progress_s;
    q = step.q;
  }
  EXPECT_GT(slowed, 0);
  double closest = 1e9;
  for (double x = -0.7; x <= 0.7; x += 0.01) {
    std::vector<double> probe = Home();
    probe[0] = x;
    closest = std::min(closest, monitor->Distance(probe, human));
  }
  EXPECT_GT(held, 100) << "the robot did not stay held while the person stood in its way; closest " << closest;
  EXPECT_LT(q[0], 0.0) << "the robot went past the person";
}

TEST(MonitoredDuration, AHumanWorkingNearTheRobotCostsItTimeWhileAtWorkAndOneFarAwayDoesNot) {
  const robot::RobotModel robot = Robot();
  // A wide slowdown zone: the human's reach decides the robot's speed.
  auto monitor = SeparationMonitor::Create(robot, Cell(), {0.05, 1.2, 0.1});
  ASSERT_TRUE(monitor.ok()) << monitor.status();
  const HumanMotionOptions human;
  const RobotTaskAction action{"PickPlace_B2", Standing(Home(), 3.0), Home()};
  // Reaching over the table towards the robot, and staying back at the far edge of the table.
  const HumanTaskMotion reaching(StandingHuman(), {0.0, 0.45, 0.8}, {0.0, 0.45, 0.8}, 3.0, human);
  const HumanTaskMotion staying_back(StandingHuman(), {0.35, 0.95, 0.8}, {0.35, 0.95, 0.8}, 3.0, human);
  const double alone = MonitoredDuration(*monitor, action, nullptr, StandingHuman(), human, 0.05, 100.0);
  const double near = MonitoredDuration(*monitor, action, &reaching, StandingHuman(), human, 0.05, 100.0);
  const double far = MonitoredDuration(*monitor, action, &staying_back, StandingHuman(), human, 0.05, 100.0);
  EXPECT_GE(alone, 3.0 - 1e-9);
  EXPECT_GT(near, alone + 0.2);
  EXPECT_LT(far, near);
  EXPECT_EQ(MonitoredDuration(*monitor, action, &reaching, StandingHuman(), human, 0.05, 1.0),
            std::numeric_limits<double>::infinity())
      << "past its limit the playback gives up";
  // Beside the human at work through a sequence of tasks, only those under way count.
  const auto beside = [&](std::vector<ScheduledHumanTask> work) {
    return MonitoredDuration(*monitor, action, work, StandingHuman(), human, 0.05, 100.0);
  };
  EXPECT_EQ(beside({}), alone);
  EXPECT_EQ(beside({{0.0, &reaching}}), near) << "one task from the start is the single-task playback";
  EXPECT_EQ(beside({{-3.0, &reaching}, {200.0, &reaching}}), alone) << "one ended before, one starts after";
  // Reaching again and again: slower than one reach, which leaves the robot free once it ends.
  EXPECT_GT(beside({{-1.5, &reaching}, {1.5, &reaching}, {4.5, &reaching}, {7.5, &reaching}}), near + 0.1);
}

}  // namespace
}  // namespace tandem::cell
