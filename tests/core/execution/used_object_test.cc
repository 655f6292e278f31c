// The cube a worker reports for a mosaic task is checked against the scene: it exists, its slot accepts
// it, it is not placed elsewhere, and no other task under way takes it.

#include "core/execution/used_object.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/common/scene_fixtures.h"

namespace tandem::execution {
namespace {

using ::testing::HasSubstr;

// Where it lies does not matter here.
model::Object Cube(const std::string& id, const std::string& colour) { return testing::Cube(id, colour, 0.0, 0.5); }

class UsedObject : public ::testing::Test {
 protected:
  void SetUp() override {
    slot_.label = "B3";
    slot_.required_tags = {{"color", "blue"}};
    model::Slot other;
    other.label = "A1";
    other.required_tags = {{"color", "blue"}};
    other.filled_by = "blue-placed";
    scene_.slots = {slot_, other};
    model::Object placed = Cube("blue-placed", "blue");
    placed.state = model::ObjectState::kPlaced;
    placed.slot_label = "A1";
    scene_.objects = {Cube("blue-1", "blue"), Cube("blue-2", "blue"), Cube("orange-1", "orange"), placed};
  }
  model::Scene scene_;
  model::Slot slot_;
};

TEST_F(UsedObject, AFreeCubeOfTheRequiredColourIsTaken) {
  EXPECT_TRUE(CheckUsedObject(scene_, slot_, "PickPlace_B3", "blue-1", {}).ok());
  // The robot's own action's cube is its to use.
  EXPECT_TRUE(CheckUsedObject(scene_, slot_, "PickPlace_B3", "blue-1", {{"blue-1", "PickPlace_B3"}}).ok());
}

TEST_F(UsedObject, ACubeOfTheWrongColourIsRefusedNamingBoth) {
  const absl::Status s = CheckUsedObject(scene_, slot_, "PickPlace_B3", "orange-1", {});
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("\"orange-1\" has tags {color=orange}; slot B3 requires {color=blue}"));
}

TEST_F(UsedObject, AnUnknownCubeIsRefused) {
  const absl::Status s = CheckUsedObject(scene_, slot_, "PickPlace_B3", "cube-9", {});
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("object_id: \"cube-9\" is no object of the scene"));
}

TEST_F(UsedObject, ACubePlacedInAnotherSlotIsRefused) {
  const absl::Status s = CheckUsedObject(scene_, slot_, "PickPlace_B3", "blue-placed", {});
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.message(), HasSubstr("is placed in slot A1"));
}

TEST_F(UsedObject, ACubeAnotherTaskUnderWayTakesIsRefused) {
  const absl::Status s = CheckUsedObject(scene_, slot_, "PickPlace_B3", "blue-2", {{"blue-2", "PickPlace_C1"}});
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.message(), HasSubstr("taken by task PickPlace_C1"));
}

TEST_F(UsedObject, ASlotThatHoldsAnotherCubeTakesNoSecond) {
  model::Slot filled = slot_;
  filled.filled_by = "blue-2";
  const absl::Status s = CheckUsedObject(scene_, filled, "PickPlace_B3", "blue-1", {});
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.message(), HasSubstr("slot B3 already holds \"blue-2\""));
}

// A finished task whose worker named no cube: the first offered one still free, else the first free cube
// (by id) the slot accepts, never a placed one or one of another colour.
TEST_F(UsedObject, TheCubeThatFilledASlotIsTheFirstOfferedStillFreeElseTheFirstAccepted) {
  EXPECT_EQ(CubeThatFilled(scene_, slot_, {"blue-placed", "blue-2", "blue-1"}), "blue-2");
  EXPECT_EQ(CubeThatFilled(scene_, slot_, {}), "blue-1");
  EXPECT_EQ(CubeThatFilled(scene_, slot_, {"ghost"}), "blue-1");
  model::Scene no_blue = scene_;
  std::erase_if(no_blue.objects, [](const model::Object& o) { return o.id == "blue-1" || o.id == "blue-2"; });
  EXPECT_EQ(CubeThatFilled(no_blue, slot_, {}), "");
}

// A done mosaic task is done again once its slot is empty, unless its own cube is still being recorded.
TEST_F(UsedObject, DoneTasksWhoseSlotIsEmptyAgainAreTheOnesToReopen) {
  auto task = [](const std::string& id, TaskStatus status) {
    TaskProgress progress;
    progress.task_id = id;
    progress.status = status;
    return progress;
  };
  const std::vector<TaskProgress> tasks = {task("PickPlace_B3", TaskStatus::kDone), task("PickPlace_A1", TaskStatus::kDone),
                                           task("PickPlace_Z9", TaskStatus::kDone), task("Inspect", TaskStatus::kDone)};
  EXPECT_EQ(TasksWhoseSlotEmptied(tasks, scene_, {}), std::vector<std::string>{"PickPlace_B3"});
  EXPECT_TRUE(TasksWhoseSlotEmptied(tasks, scene_, {"B3"}).empty()) << "B3's cube is being recorded";
  EXPECT_TRUE(TasksWhoseSlotEmptied({task("PickPlace_B3", TaskStatus::kRunning)}, scene_, {}).empty());
}

}  // namespace
}  // namespace tandem::execution
