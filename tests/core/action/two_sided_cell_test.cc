// The two-sided cell (data/scenes/mosaic-50-two-sided.json): its scene can be stored, and its robot tasks
// can be planned: each orange cube out of its bin, each blue slot filled.

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "core/action/action_planner.h"
#include "core/action/pick_and_place.h"
#include "core/collision/collision_world.h"
#include "tests/common/shipped_scenes.h"
#include "tests/core/action/planning_fixtures.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action {
namespace {

using collision::testing::Robot;
using testing::Capped;
using testing::ExpectValidPickAndPlace;
using testing::Options;
using testing::WorldOf;

struct TwoSidedCell {
  model::Scene scene = tandem::testing::ShippedScene("mosaic-50-two-sided");
  std::shared_ptr<const collision::CollisionWorld> world = WorldOf(scene);
  robot::InverseKinematics ik{Robot()};
};

const TwoSidedCell& Cell() {
  static const TwoSidedCell* cell = new TwoSidedCell;
  return *cell;
}

std::vector<std::string> SlotsOf(const model::Scene& scene, const std::string& colour) {
  std::vector<std::string> labels;
  for (const model::Slot& slot : scene.slots) {
    if (slot.required_tags.at("color") == colour) labels.push_back(slot.label);
  }
  return labels;
}

TEST(TwoSidedCell, ItsSceneCanBeStored) {
  const absl::Status stored = collision::ValidateStorableScene(Robot(), Cell().scene);
  EXPECT_TRUE(stored.ok()) << stored;
}

TEST(TwoSidedCell, EveryOrangeCubeComesOutOfItsBinIntoAnOrangeSlot) {
  const TwoSidedCell& cell = Cell();
  std::vector<std::string> cubes;
  for (const model::Object& object : cell.scene.objects) {
    if (object.tags.at("color") == "orange") cubes.push_back(object.id);
  }
  const std::vector<std::string> slots = SlotsOf(cell.scene, "orange");
  ASSERT_EQ(cubes.size(), 11u);
  ASSERT_EQ(slots.size(), cubes.size());
  for (size_t i = 0; i < cubes.size(); ++i) {
    SCOPED_TRACE(cubes[i] + " into " + slots[i]);
    ObjectSelector selector;
    selector.object_id = cubes[i];
    auto plan = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), selector, slots[i],
                           collision::testing::kHome, Options(ActionStrategy::kMultiGoal, i + 1), Capped());
    ASSERT_TRUE(plan.ok()) << plan.status();
    EXPECT_EQ(plan->object_id, cubes[i]);
    ExpectValidPickAndPlace(cell.scene, cell.world, *plan, collision::testing::kHome, slots[i], {},
                            {{"color", "orange"}});
  }
}

TEST(TwoSidedCell, EveryBlueSlotIsFilled) {
  const TwoSidedCell& cell = Cell();
  ObjectSelector blue;
  blue.tags = {{"color", "blue"}};
  std::uint64_t seed = 1;
  const std::vector<std::string> blue_slots = SlotsOf(cell.scene, "blue");
  ASSERT_EQ(blue_slots.size(), 27u);
  for (const std::string& slot : blue_slots) {
    SCOPED_TRACE(slot);
    auto plan = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), blue, slot, collision::testing::kHome,
                           Options(ActionStrategy::kMultiGoal, seed++), Capped());
    ASSERT_TRUE(plan.ok()) << plan.status();
    ExpectValidPickAndPlace(cell.scene, cell.world, *plan, collision::testing::kHome, slot, {}, {{"color", "blue"}});
  }
}

}  // namespace
}  // namespace tandem::action
