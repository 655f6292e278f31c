#include "proto/convert/scene_convert.h"

#include <gtest/gtest.h>

#include "proto/convert/json_files.h"
#include "tests/common/scene_fixtures.h"
#include "tests/common/shipped_scenes.h"

namespace tandem::convert {
namespace {

TEST(SceneConvert, TheWholeSceneRoundTrips) {
  model::Scene scene = testing::SmallScene();
  scene.guarded = true;
  scene.separation_monitoring = {0.1, 0.8, 0.25};
  const auto back = FromProto(ToProto(scene));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, scene);
}

TEST(SceneConvert, SeparationMonitoringIsWrittenOutInFull) {
  const v1::SeparationMonitoring out = ToProto(testing::SmallScene()).separation_monitoring();
  EXPECT_EQ(out.protective_distance_m(), 0.05);
  EXPECT_EQ(out.slowdown_distance_m(), 0.30);
  EXPECT_EQ(out.reduced_speed_fraction(), 0.1);
}

TEST(SceneConvert, AnUnsetOrAllZeroSeparationMonitoringReadsAsTheDefaults) {
  v1::Scene scene = ToProto(testing::SmallScene());
  scene.clear_separation_monitoring();
  EXPECT_EQ(FromProto(scene)->separation_monitoring, model::SeparationMonitoring{});
  scene.mutable_separation_monitoring();  // present, all three zero
  EXPECT_EQ(FromProto(scene)->separation_monitoring, model::SeparationMonitoring{});
}

// Only all three zero means "not given": a partly given message is taken as it is, for validation to judge.
TEST(SceneConvert, APartlyGivenSeparationMonitoringIsTakenAsGiven) {
  v1::Scene scene;
  scene.mutable_separation_monitoring()->set_slowdown_distance_m(0.5);
  EXPECT_EQ(FromProto(scene)->separation_monitoring, (model::SeparationMonitoring{0.0, 0.5, 0.0}));
}

TEST(SceneConvert, JsonNamesTheFieldSeparationMonitoring) {
  const auto scene = SceneFromJson(R"({"separationMonitoring": {"protectiveDistanceM": 0.1,
                                                                  "slowdownDistanceM": 0.6,
                                                                  "reducedSpeedFraction": 0.2}})",
                                   "scene_json");
  ASSERT_TRUE(scene.ok()) << scene.status();
  EXPECT_EQ(scene->separation_monitoring, (model::SeparationMonitoring{0.1, 0.6, 0.2}));
  EXPECT_EQ(SceneFromJson("{}", "scene_json")->separation_monitoring, model::SeparationMonitoring{});
}

TEST(SceneConvert, TheShippedScenesReadTheDefaults) {
  EXPECT_EQ(testing::ShippedScene("mosaic-4").separation_monitoring, model::SeparationMonitoring{});
}

}  // namespace
}  // namespace tandem::convert
