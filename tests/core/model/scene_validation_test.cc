#include "core/model/scene_validation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "core/common/str_cat.h"
#include "tests/common/scene_fixtures.h"

namespace tandem::model {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// The status is INVALID_ARGUMENT and its message starts with the field path.
void ExpectInvalid(const absl::Status& status, const std::string& field_prefix, const std::string& names_value) {
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
  EXPECT_THAT(std::string(status.message()), AllOf(StartsWith(field_prefix), HasSubstr(names_value)));
}

TEST(SceneValidation, AcceptsTheSmallScene) { EXPECT_TRUE(ValidateScene(testing::SmallScene()).ok()); }

TEST(SceneValidation, RejectsNonFiniteCoordinatesNamingTheField) {
  Scene scene = testing::SmallScene();
  scene.objects[1].pose.position.y = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid(ValidateScene(scene), "objects[1].pose.position.y", "nan");
  scene = testing::SmallScene();
  scene.slots[0].pose.position.z = std::numeric_limits<double>::infinity();
  ExpectInvalid(ValidateScene(scene), "slots[0].pose.position.z", "inf");
}

TEST(SceneValidation, RejectsPositionsOutsideTheCellsRangeAndSizesBeyondTheMaximum) {
  Scene scene = testing::SmallScene();
  scene.objects[0].pose.position.x = kMaxCoordinate_m + 1.0;
  ExpectInvalid(ValidateScene(scene), "objects[0].pose.position.x", "101 m is not a coordinate within 100 m");
  scene = testing::SmallScene();
  scene.objects[0].size.y = 1e200;
  ExpectInvalid(ValidateScene(scene), "objects[0].size.y", "1e+200 must be a length > 0 and <= 20 m");
  scene = testing::SmallScene();
  scene.objects[0].pose.position.x = -kMaxCoordinate_m;  // the range's edge is inside it
  EXPECT_TRUE(ValidateScene(scene).ok());
}

TEST(SceneValidation, AMessageQuotesOnlyAShortEscapedPrefixOfWhatWasSent) {
  Scene scene = testing::SmallScene();
  scene.objects[0].tags["color"] = std::string(10000, 'b');
  const absl::Status status = ValidateScene(scene);
  EXPECT_THAT(std::string(status.message()), HasSubstr("...(10000 bytes)"));
  EXPECT_LT(status.message().size(), 300u);
  scene = testing::SmallScene();
  scene.objects[0].id = "cube\n[forged] line";
  EXPECT_THAT(std::string(ValidateScene(scene).message()), HasSubstr("\"cube\\x0a[forged] line\""));
}

TEST(SceneValidation, ASceneOrAFilterBeyondItsCapsIsRefused) {
  Scene scene = testing::SmallScene();
  scene.objects.resize(kMaxObjects + 1, scene.objects.front());
  ExpectInvalid(ValidateScene(scene), "objects", "10001 of them; a scene holds at most 10000");
  Tags filter;
  for (size_t i = 0; i <= kMaxTagFilters; ++i) filter[StrCat("k", i)] = "v";
  ExpectInvalid(ValidateTagFilter(filter, "tags"), "tags", "17 tags; a filter takes at most 16");
  filter.erase(filter.begin());
  EXPECT_TRUE(ValidateTagFilter(filter, "tags").ok());
}

TEST(SceneValidation, RejectsNonUnitQuaternionsInsteadOfNormalizing) {
  Scene scene = testing::SmallScene();
  scene.objects[2].pose.orientation = {0, 0, 0.5, 0.5};
  ExpectInvalid(ValidateScene(scene), "objects[2].pose.orientation", "norm 0.7071067811865476");
  scene.objects[2].pose.orientation = {0, 0, 0, 0};
  ExpectInvalid(ValidateScene(scene), "objects[2].pose.orientation", "norm 0");
}

TEST(SceneValidation, AcceptsQuaternionsWithinTolerance) {
  Scene scene = testing::SmallScene();
  scene.objects[0].pose.orientation = {0, 0, 0.70710678, 0.70710678};  // norm 1 - 6e-9
  EXPECT_TRUE(ValidateScene(scene).ok());
}

TEST(SceneValidation, RejectsDuplicateIdsAndLabels) {
  Scene scene = testing::SmallScene();
  scene.objects[2].id = "cube-blue-01";
  ExpectInvalid(ValidateScene(scene), "objects[2].id", "\"cube-blue-01\" duplicates objects[0]");
  scene = testing::SmallScene();
  scene.slots[1].label = "A1";
  ExpectInvalid(ValidateScene(scene), "slots[1].label", "\"A1\" duplicates slots[0]");
}

TEST(SceneValidation, RejectsMalformedIdsLabelsAndTags) {
  Scene scene = testing::SmallScene();
  scene.objects[0].id = "cube 1";
  ExpectInvalid(ValidateScene(scene), "objects[0].id", "\"cube 1\"");
  scene = testing::SmallScene();
  scene.objects[0].id = "";
  ExpectInvalid(ValidateScene(scene), "objects[0].id", "\"\"");
  scene = testing::SmallScene();
  scene.slots[0].label = "1A";
  ExpectInvalid(ValidateScene(scene), "slots[0].label", "\"1A\"");
  scene = testing::SmallScene();
  scene.objects[1].tags = {{"", "blue"}};
  ExpectInvalid(ValidateScene(scene), "objects[1].tags", "key \"\"");
  scene.objects[1].tags = {{"Color", "blue"}};
  ExpectInvalid(ValidateScene(scene), "objects[1].tags", "key \"Color\"");
  scene.objects[1].tags = {{"color", ""}};
  ExpectInvalid(ValidateScene(scene), "objects[1].tags[color]", "\"\"");
  scene.objects[1].tags = {{"color", "light blue"}};
  ExpectInvalid(ValidateScene(scene), "objects[1].tags[color]", "\"light blue\"");
}

TEST(SceneValidation, EscapesControlCharactersInMessages) {
  Scene scene = testing::SmallScene();
  scene.objects[0].id = "bad\nid";
  const absl::Status status = ValidateScene(scene);
  ExpectInvalid(status, "objects[0].id", "\"bad\\x0aid\"");
  EXPECT_EQ(std::string(status.message()).find('\n'), std::string::npos);
}

TEST(SceneValidation, RejectsUnknownSlotLabelsAndDoubleOccupancy) {
  Scene scene = testing::SmallScene();
  scene.objects[0].state = ObjectState::kPlaced;
  scene.objects[0].slot_label = "Z9";
  ExpectInvalid(ValidateScene(scene), "objects[0].slot_label", "\"Z9\" names no slot");
  scene.objects[0].slot_label = "A1";
  EXPECT_TRUE(ValidateScene(scene).ok());
  scene.objects[1].state = ObjectState::kPlaced;
  scene.objects[1].slot_label = "A1";
  ExpectInvalid(ValidateScene(scene), "objects[1].slot_label", "already filled by objects[0]");
}

TEST(SceneValidation, PlacementNeedsStateAndSlotTogether) {
  Scene scene = testing::SmallScene();
  scene.objects[0].state = ObjectState::kPlaced;
  ExpectInvalid(ValidateScene(scene), "objects[0].slot_label", "PLACED");
  scene.objects[0].state = ObjectState::kFree;
  scene.objects[0].slot_label = "A1";
  ExpectInvalid(ValidateScene(scene), "objects[0].slot_label", "state is free");
}

TEST(SceneValidation, FilledByMustAgreeWithTheObjects) {
  Scene scene = testing::SmallScene();
  scene.slots[0].filled_by = "cube-nope";
  ExpectInvalid(ValidateScene(scene), "slots[0].filled_by", "\"cube-nope\" names no object");
  scene.slots[0].filled_by = "cube-blue-01";
  ExpectInvalid(ValidateScene(scene), "slots[0].filled_by", "has slot_label \"\"");
  scene.objects[0].state = ObjectState::kPlaced;
  scene.objects[0].slot_label = "A1";
  EXPECT_TRUE(ValidateScene(scene).ok());
}

TEST(SceneValidation, RejectsBadShapesAndSizes) {
  Scene scene = testing::SmallScene();
  scene.obstacles[0].shape = std::monostate{};
  ExpectInvalid(ValidateScene(scene), "obstacles[0].shape", "no geometry");
  scene.obstacles[0].shape = Box{{1, -1, 1}};
  ExpectInvalid(ValidateScene(scene), "obstacles[0].shape.box.size.y", "-1");
  scene.obstacles[0].shape = Cylinder{0.1, 0};
  ExpectInvalid(ValidateScene(scene), "obstacles[0].shape.cylinder.length", "0");
  scene = testing::SmallScene();
  scene.objects[0].size.x = 0;
  ExpectInvalid(ValidateScene(scene), "objects[0].size.x", "0 must be");
  scene = testing::SmallScene();
  scene.objects[0].kind = ObjectKind::kUnspecified;
  ExpectInvalid(ValidateScene(scene), "objects[0].kind", "must be set");
}

TEST(SceneValidation, RobotConfigurationNeedsOnePositionPerUniqueJoint) {
  Scene scene = testing::SmallScene();
  scene.robot.positions.pop_back();
  ExpectInvalid(ValidateScene(scene), "robot", "7 joint_names but 6 positions");
  scene = testing::SmallScene();
  scene.robot.joint_names[3] = "track_joint";
  ExpectInvalid(ValidateScene(scene), "robot.joint_names[3]", "\"track_joint\" appears twice");
  scene = testing::SmallScene();
  scene.robot.positions[2] = std::numeric_limits<double>::infinity();
  ExpectInvalid(ValidateScene(scene), "robot.positions[2]", "inf");
}

TEST(SceneValidation, HumanPoseIsChecked) {
  Scene scene = testing::SmallScene();
  scene.human.pose.orientation = {1, 1, 0, 0};
  ExpectInvalid(ValidateScene(scene), "human.pose.orientation", "norm 1.41421");
}

TEST(SceneValidation, SeparationMonitoringTakesOrderedFiniteDistancesAndAFractionOfFullSpeed) {
  EXPECT_TRUE(ValidateSeparationMonitoring({}, "ssm").ok());  // the defaults
  EXPECT_TRUE(ValidateSeparationMonitoring({0.0, kMaxSlowdownDistance_m, 1.0}, "ssm").ok());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ExpectInvalid(ValidateSeparationMonitoring({nan, 0.3, 0.1}, "ssm"), "ssm.protective_distance_m", "nan");
  ExpectInvalid(ValidateSeparationMonitoring({0.05, inf, 0.1}, "ssm"), "ssm.slowdown_distance_m", "inf");
  ExpectInvalid(ValidateSeparationMonitoring({-0.01, 0.3, 0.1}, "ssm"), "ssm.protective_distance_m",
                "-0.01 m must be >= 0");
  ExpectInvalid(ValidateSeparationMonitoring({0.05, 0.02, 0.1}, "ssm"), "ssm.slowdown_distance_m",
                "0.02 m must exceed protective_distance_m 0.05 m");
  ExpectInvalid(ValidateSeparationMonitoring({0.05, 0.05, 0.1}, "ssm"), "ssm.slowdown_distance_m", "0.05 m");
  ExpectInvalid(ValidateSeparationMonitoring({0.05, 5.5, 0.1}, "ssm"), "ssm.slowdown_distance_m",
                "5.5 m must be <= 5 m");
  for (double fraction : {0.0, -0.1, 1.5, nan}) {
    SCOPED_TRACE(fraction);
    ExpectInvalid(ValidateSeparationMonitoring({0.05, 0.3, fraction}, "ssm"), "ssm.reduced_speed_fraction",
                  StrCat(fraction, " must be a fraction of full speed in (0, 1]"));
  }
}

TEST(SceneValidation, SeparationMonitoringIsCheckedWithTheScene) {
  Scene scene = testing::SmallScene();
  scene.separation_monitoring.slowdown_distance_m = 0.02;
  ExpectInvalid(ValidateScene(scene), "separation_monitoring.slowdown_distance_m", "0.02 m");
}

TEST(SceneTags, HasAllTagsMatchesSubsets) {
  const Tags tags = {{"color", "blue"}, {"size", "small"}};
  EXPECT_TRUE(HasAllTags(tags, {}));
  EXPECT_TRUE(HasAllTags(tags, {{"color", "blue"}}));
  EXPECT_FALSE(HasAllTags(tags, {{"color", "white"}}));
  EXPECT_FALSE(HasAllTags(tags, {{"shape", "cube"}}));
}

TEST(SceneSlots, FindSlotAndPlaceObjectInSlot) {
  Scene scene = testing::SmallScene();
  ASSERT_NE(FindSlot(scene, "A2"), nullptr);
  EXPECT_EQ(FindSlot(scene, "A2")->label, "A2");
  EXPECT_EQ(FindSlot(scene, "Z9"), nullptr);

  const Scene before = scene;
  EXPECT_FALSE(PlaceObjectInSlot(scene, "cube-blue-01", "Z9"));
  EXPECT_FALSE(PlaceObjectInSlot(scene, "cube-red-01", "A1"));
  EXPECT_EQ(scene, before);

  ASSERT_TRUE(PlaceObjectInSlot(scene, "cube-blue-01", "A1"));
  const Object& placed = scene.objects[0];
  EXPECT_EQ(placed.id, "cube-blue-01");
  EXPECT_EQ(placed.state, ObjectState::kPlaced);
  EXPECT_EQ(placed.slot_label, "A1");
  EXPECT_EQ(placed.pose, FindSlot(scene, "A1")->pose);
  EXPECT_TRUE(ValidateScene(scene).ok());
}

TEST(SceneNames, ParseInvertsToString) {
  for (ObjectState state : {ObjectState::kFree, ObjectState::kGrasped, ObjectState::kPlaced}) {
    EXPECT_EQ(ParseObjectState(ToString(state)), state);
  }
  EXPECT_EQ(ParseObjectKind("cube"), ObjectKind::kCube);
  EXPECT_EQ(ParseObjectKind("sphere"), std::nullopt);
}

}  // namespace
}  // namespace tandem::model
