// RobotService over real gRPC on the 50-cube scene: FK, IK of a slot's top grasp with the collision state
// of every solution, collision checks with named contacts (a table edited to hold the robot included), and
// requests with bad fields.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tandem/v1/robot.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

using ::testing::HasSubstr;

// Calls of this suite get 30 s unless they say otherwise.
constexpr double kCallS = 30;

class RobotServiceTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerTest::SetUp();
    if (HasFatalFailure()) return;
    ASSERT_TRUE(ImportDataScene(server_->channel(), "scenes/mosaic-50.json").ok());
    robot_ = v1::RobotService::NewStub(server_->channel());
  }

  v1::RobotConfiguration Home() {
    v1::RobotConfiguration home;
    for (double q : {0.0, 0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0}) home.add_positions(q);
    return home;
  }

  std::unique_ptr<v1::RobotService::Stub> robot_;
};

TEST_F(RobotServiceTest, ModelListsTheSevenJoints) {
  v1::GetRobotModelResponse model;
  ASSERT_TRUE(robot_->GetRobotModel(CallContext(kCallS).get(), {}, &model).ok());
  ASSERT_EQ(model.joints_size(), 7);
  EXPECT_EQ(model.joints(0).name(), "track_joint");
  EXPECT_EQ(model.joints(0).type(), v1::JOINT_TYPE_PRISMATIC);
  EXPECT_TRUE(model.analytic_ik());
}

TEST_F(RobotServiceTest, IkOfASlotListsSolutionsWhoseFkReachesIt) {
  v1::ComputeIkRequest request;
  request.set_slot_label("B2");
  request.set_max_solutions(50);
  v1::ComputeIkResponse response;
  const grpc::Status status = robot_->ComputeIk(CallContext(kCallS).get(), request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_GT(response.total_solutions(), 8);
  EXPECT_GT(response.collision_free_solutions(), 0);
  ASSERT_EQ(response.solutions_size(), 50);
  EXPECT_FALSE(response.solutions(0).in_collision());  // collision-free ones first
  for (const auto& solution : response.solutions()) {
    v1::ComputeFkRequest fk;
    *fk.mutable_configuration() = solution.configuration();
    v1::ComputeFkResponse pose;
    ASSERT_TRUE(robot_->ComputeFk(CallContext(kCallS).get(), fk, &pose).ok());
    const auto& p = pose.tool().pose().position();
    const auto& target = response.tool_pose().position();
    EXPECT_NEAR(std::hypot(p.x() - target.x(), p.y() - target.y(), p.z() - target.z()), 0.0, 1e-6);
    EXPECT_EQ(solution.in_collision(), solution.contacts_size() > 0);
  }
}

TEST_F(RobotServiceTest, CollisionCheckNamesContacts) {
  v1::CheckCollisionRequest free;
  *free.mutable_configuration() = Home();
  v1::CheckCollisionResponse response;
  ASSERT_TRUE(robot_->CheckCollision(CallContext(kCallS).get(), free, &response).ok());
  EXPECT_FALSE(response.in_collision());
  EXPECT_GT(response.min_distance_m(), 0.0);

  v1::CheckCollisionRequest folded;  // the elbow folded back drives the wrist into the shoulder
  for (double q : {0.0, 0.0, 0.0, 3.1, 0.0, 0.0, 0.0}) folded.mutable_configuration()->add_positions(q);
  ASSERT_TRUE(robot_->CheckCollision(CallContext(kCallS).get(), folded, &response).ok());
  EXPECT_TRUE(response.in_collision());
  ASSERT_GT(response.contacts_size(), 0);
  EXPECT_FALSE(response.contacts(0).link().empty());
  EXPECT_FALSE(response.contacts(0).other().empty());
}

TEST_F(RobotServiceTest, ATableGrownAroundTheRobotIsACollision) {
  // The stored configuration is free in the shipped scene; with the table ten times larger the whole
  // robot is inside it, which the allowed-collision matrix must not excuse as "always in contact".
  v1::CheckCollisionResponse response;
  ASSERT_TRUE(robot_->CheckCollision(CallContext(kCallS).get(), {}, &response).ok());
  EXPECT_FALSE(response.in_collision());

  const auto scenes = v1::SceneService::NewStub(server_->channel());
  v1::GetSceneResponse stored;
  ASSERT_TRUE(scenes->GetScene(CallContext(kCallS).get(), {}, &stored).ok());
  v1::ImportSceneRequest grown;
  *grown.mutable_scene() = stored.scene();
  bool found = false;
  for (v1::Obstacle& obstacle : *grown.mutable_scene()->mutable_obstacles()) {
    if (obstacle.id() != "table") continue;
    v1::Vector3& size = *obstacle.mutable_shape()->mutable_box()->mutable_size();
    size.set_x(10 * size.x());
    size.set_y(10 * size.y());
    size.set_z(10 * size.z());
    found = true;
  }
  ASSERT_TRUE(found);
  v1::ImportSceneResponse imported;
  const grpc::Status status = scenes->ImportScene(CallContext(kCallS).get(), grown, &imported);
  ASSERT_TRUE(status.ok()) << status.error_message();

  ASSERT_TRUE(robot_->CheckCollision(CallContext(kCallS).get(), {}, &response).ok());
  EXPECT_TRUE(response.in_collision());
  EXPECT_EQ(response.min_distance_m(), 0.0);
  std::vector<std::string> against_table;
  for (const auto& contact : response.contacts()) {
    if (contact.other() == "table") against_table.push_back(contact.link());
  }
  EXPECT_THAT(against_table, ::testing::IsSupersetOf({"carriage", "upper_arm_link", "wrist_3_link"}));
}

TEST_F(RobotServiceTest, BadConfigurationsAndTargetsAreNamed) {
  v1::ComputeFkRequest short_vector;
  short_vector.mutable_configuration()->add_positions(0.0);
  v1::ComputeFkResponse pose;
  grpc::Status status = robot_->ComputeFk(CallContext(kCallS).get(), short_vector, &pose);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("configuration.positions: 1 values for 7 joints"));

  v1::ComputeFkRequest beyond;
  *beyond.mutable_configuration() = Home();
  beyond.mutable_configuration()->set_positions(0, 2.0);  // the track ends at 0.75 m
  status = robot_->ComputeFk(CallContext(kCallS).get(), beyond, &pose);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("track_joint"));

  v1::ComputeIkRequest unknown_slot;
  unknown_slot.set_slot_label("Z9");
  v1::ComputeIkResponse ik;
  status = robot_->ComputeIk(CallContext(kCallS).get(), unknown_slot, &ik);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(status.error_message(), HasSubstr("\"Z9\""));

  v1::ComputeIkRequest out_of_reach;
  out_of_reach.mutable_pose()->mutable_position()->set_z(5.0);
  ASSERT_TRUE(robot_->ComputeIk(CallContext(kCallS).get(), out_of_reach, &ik).ok());
  EXPECT_EQ(ik.total_solutions(), 0);
}

TEST_F(RobotServiceTest, CliListsIkSolutionsWithTheirCollisionState) {
  const auto result = RunCli({"--server", server_->address(), "robot", "ik", "--slot", "B2", "--max", "5"});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, HasSubstr("collision-free"));
  EXPECT_THAT(result.out, HasSubstr("track_joint"));
  EXPECT_THAT(result.out, HasSubstr("free"));
  const auto check = RunCli({"--server", server_->address(), "robot", "check", "0", "0", "0", "3.1", "0", "0", "0"});
  EXPECT_EQ(check.exit_code, 0) << check.err;
  EXPECT_THAT(check.out, HasSubstr("IN COLLISION"));
}

}  // namespace
}  // namespace tandem::testing
