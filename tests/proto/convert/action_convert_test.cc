// A movement as the API carries it and back: the robot's driver reads what PlanAction and a dispatch send
// in its own joint order, whatever order the message names the joints in.

#include "proto/convert/execution/action_convert.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

namespace tandem::convert {
namespace {

using ::testing::HasSubstr;

const std::vector<std::string> kJoints = {"track", "shoulder", "elbow"};

action::PlannedMovement Planned() {
  action::PlannedMovement movement;
  movement.name = "pick";
  movement.goal = {0.5, -1.0, 2.0};
  movement.trajectory.samples = {{{0.0, -0.5, 1.5}, {0.0, 0.0, 0.0}, 0.0},
                                 {{0.25, -0.75, 1.75}, {0.1, -0.2, 0.3}, 0.4},
                                 {{0.5, -1.0, 2.0}, {0.0, 0.0, 0.0}, 0.8}};
  movement.trajectory.duration_s = 0.8;
  movement.cost_rad = 1.25;
  movement.duration_s = 0.8;
  movement.goal_count = 12;
  movement.source = action::PathSource::kCacheFallback;
  return movement;
}

TEST(ActionConvert, AMovementComesBackAsItWasSent) {
  const action::PlannedMovement sent = Planned();
  auto back = FromProto(ToProto(sent, kJoints), kJoints);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->name, sent.name);
  EXPECT_EQ(back->goal, sent.goal);
  ASSERT_EQ(back->trajectory.samples.size(), sent.trajectory.samples.size());
  for (size_t i = 0; i < sent.trajectory.samples.size(); ++i) {
    EXPECT_EQ(back->trajectory.samples[i].positions, sent.trajectory.samples[i].positions);
    EXPECT_EQ(back->trajectory.samples[i].velocities, sent.trajectory.samples[i].velocities);
    EXPECT_EQ(back->trajectory.samples[i].time_s, sent.trajectory.samples[i].time_s);
  }
  EXPECT_EQ(back->trajectory.duration_s, 0.8);
  EXPECT_EQ(back->cost_rad, sent.cost_rad);
  EXPECT_EQ(back->duration_s, sent.duration_s);
  EXPECT_EQ(back->goal_count, sent.goal_count);
  EXPECT_EQ(back->source, sent.source);
}

TEST(ActionConvert, JointsAreReadInTheRobotsOrderWhateverTheMessagesOrder) {
  // The message names the joints elbow, track, shoulder, plus one the robot does not have.
  const std::vector<std::string> sender = {"elbow", "gripper", "track", "shoulder"};
  v1::Movement message;
  message.set_name("place");
  for (const auto& joint : sender) message.mutable_trajectory()->add_joint_names(joint);
  auto* point = message.mutable_trajectory()->add_points();
  for (double q : {3.0, 9.0, 1.0, 2.0}) point->add_positions(q);
  for (double v : {0.3, 0.9, 0.1, 0.2}) point->add_velocities(v);
  for (const auto& joint : sender) message.mutable_goal()->add_joint_names(joint);
  for (double q : {30.0, 90.0, 10.0, 20.0}) message.mutable_goal()->add_positions(q);
  auto read = FromProto(message, kJoints);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(read->goal, (std::vector<double>{10.0, 20.0, 30.0}));
  ASSERT_EQ(read->trajectory.samples.size(), 1u);
  EXPECT_EQ(read->trajectory.samples[0].positions, (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(read->trajectory.samples[0].velocities, (std::vector<double>{0.1, 0.2, 0.3}));
}

TEST(ActionConvert, AGripperCommandHasItsDurationAndNoSamples) {
  v1::Movement message;
  message.set_name("close_gripper");
  message.set_duration_s(0.5);
  auto read = FromProto(message, kJoints);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_TRUE(read->trajectory.samples.empty());
  EXPECT_TRUE(read->goal.empty());
  EXPECT_EQ(read->duration_s, 0.5);
  EXPECT_EQ(read->source, action::PathSource::kPlanned) << "UNSPECIFIED reads as planned";
}

TEST(ActionConvert, AMovementThatCannotBePlayedIsRefusedNamingItAndWhatIsWrong) {
  v1::Movement missing = ToProto(Planned(), {"track", "shoulder", "wrist"});
  auto no_elbow = FromProto(missing, kJoints);
  EXPECT_EQ(no_elbow.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(no_elbow.status().message()), HasSubstr("movement pick"));
  EXPECT_THAT(std::string(no_elbow.status().message()), HasSubstr("no joint elbow"));

  v1::Movement short_point = ToProto(Planned(), kJoints);
  short_point.mutable_trajectory()->mutable_points(1)->mutable_positions()->RemoveLast();
  auto too_short = FromProto(short_point, kJoints);
  EXPECT_EQ(too_short.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(too_short.status().message()), HasSubstr("movement pick: point 1 positions has 2 values"));

  v1::Movement odd_velocities = ToProto(Planned(), kJoints);
  odd_velocities.mutable_trajectory()->mutable_points(2)->mutable_velocities()->RemoveLast();
  auto odd = FromProto(odd_velocities, kJoints);
  EXPECT_THAT(std::string(odd.status().message()), HasSubstr("point 2 velocities"));

  v1::Movement unknown_source = ToProto(Planned(), kJoints);
  unknown_source.set_path_source(static_cast<v1::PathSource>(v1::PathSource_MAX + 1));
  auto unknown = FromProto(unknown_source, kJoints);
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(unknown.status().message()), HasSubstr("path_source: unknown enum value"));
}

TEST(ActionConvert, EveryPathSourceMapsBothWaysOneToOne) {
  std::set<int> seen;
  for (const auto source : {action::PathSource::kPlanned, action::PathSource::kCacheHit, action::PathSource::kCacheMiss,
                            action::PathSource::kCacheFallback}) {
    const v1::PathSource api = ToProto(source);
    EXPECT_NE(api, v1::PATH_SOURCE_UNSPECIFIED);
    EXPECT_TRUE(seen.insert(api).second) << v1::PathSource_Name(api);
    auto back = FromProto(api);
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, source);
  }
  // Every API value but UNSPECIFIED has its core value.
  EXPECT_EQ(seen.size(), static_cast<size_t>(v1::PathSource_MAX));
}

}  // namespace
}  // namespace tandem::convert
