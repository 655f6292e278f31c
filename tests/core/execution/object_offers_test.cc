// The cubes a human task is offered: free ones its slot accepts, not those the robot is taking, the
// nearest first, as many as asked.

#include "core/execution/object_offers.h"

#include <gtest/gtest.h>

#include "tests/common/scene_fixtures.h"

namespace tandem::execution {
namespace {

// A cube on the slot's row, `x` along it.
model::Object Cube(const std::string& id, const std::string& colour, double x, model::ObjectState state = model::ObjectState::kFree) {
  model::Object cube = testing::Cube(id, colour, x, 0.5);
  cube.state = state;
  return cube;
}

TEST(ObjectOffers, TheNearestFreeAcceptedCubesNotTakenByTheRobot) {
  model::Scene scene;
  model::Slot slot;
  slot.label = "A1";
  slot.pose.position = {0.0, 0.5, 0.775};
  slot.required_tags = {{"color", "blue"}};
  scene.slots = {slot};
  scene.objects = {Cube("far", "blue", 0.6),       Cube("near", "blue", 0.1),  Cube("white", "white", 0.05),
                   Cube("taken", "blue", 0.08),    Cube("placed", "blue", 0.02, model::ObjectState::kPlaced),
                   Cube("middle", "blue", -0.3),   Cube("tie", "blue", -0.1)};
  EXPECT_EQ(OfferedObjects(scene, slot, {"taken"}), (std::vector<std::string>{"near"}));
  // Ties (0.1 m both ways) by id.
  EXPECT_EQ(OfferedObjects(scene, slot, {"taken"}, 3), (std::vector<std::string>{"near", "tie", "middle"}));
  EXPECT_EQ(OfferedObjects(scene, slot, {"taken"}, 10), (std::vector<std::string>{"near", "tie", "middle", "far"}));
  EXPECT_TRUE(OfferedObjects(scene, slot, {"taken", "near", "tie", "middle", "far"}).empty());
}

}  // namespace
}  // namespace tandem::execution
