#include "db/execution_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "SQLiteCpp/Database.h"
#include "db/scene_store.h"
#include "tests/common/scene_fixtures.h"

namespace tandem::db {
namespace {

using ::testing::HasSubstr;

class ExecutionStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = std::filesystem::temp_directory_path() /
                 ("tandem-executions-" + std::to_string(::getpid()) + "-" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(directory_);
    const std::string path = (directory_ / "scene.db").string();
    auto scene = SceneStore::Open(path);
    ASSERT_TRUE(scene.ok()) << scene.status();
    scene_ = *std::move(scene);
    auto executions = ExecutionStore::Open(path);
    ASSERT_TRUE(executions.ok()) << executions.status();
    executions_ = *std::move(executions);
    ASSERT_TRUE(scene_->ImportScene(testing::SmallScene()).ok());
    ASSERT_TRUE(executions_->Create({"exec-1", "running", "{}", "{\"seed\":\"7\"}"}).ok());
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  // The writes of one report that finished a task: its event, and its cube placed in its slot.
  static StoredExecution Progress() { return {"exec-1", "running", "{\"progress\":1}", {}}; }
  static std::vector<StoredExecutionEvent> Finished() { return {{12.5, "FINISHED", "PickPlace_A1", "ur5", "cube-blue-01"}}; }

  std::filesystem::path directory_;
  std::unique_ptr<SceneStore> scene_;
  std::unique_ptr<ExecutionStore> executions_;
};

TEST_F(ExecutionStoreTest, UpdateAppendsTheHistoryAndReplacesTheSnapshot) {
  ASSERT_TRUE(executions_->Update(Progress(), 0, Finished()).ok());
  ASSERT_TRUE(executions_->Update({"exec-1", "succeeded", "{}", {}}, 1, {{13.0, "SUCCEEDED", "", "", ""}}).ok());
  EXPECT_EQ(executions_->Get("exec-1")->state, "succeeded");
  EXPECT_EQ(executions_->Get("exec-1")->request, "{\"seed\":\"7\"}") << "the start request stays as created";
  const auto events = *executions_->Events("exec-1");
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].task_id, "PickPlace_A1");
  EXPECT_EQ(events[1].kind, "SUCCEEDED");
  EXPECT_EQ(executions_->Update({"exec-9", "running", "{}", {}}, 0, {}).code(), absl::StatusCode::kNotFound);
}

TEST_F(ExecutionStoreTest, AnEventAndItsSceneEffectAreCommittedTogether) {
  const std::int64_t version = *scene_->Version();
  auto recorded = scene_->RecordTasksDone({{"cube-blue-01", "A1", std::nullopt}}, [](SQLite::Database& database) {
    return ExecutionStore::WriteUpdate(database, Progress(), 0, Finished());
  });
  ASSERT_TRUE(recorded.ok()) << recorded.status();
  EXPECT_EQ(recorded->second, version + 1);
  ASSERT_EQ(recorded->first.size(), 1u);
  EXPECT_EQ(recorded->first[0].slot_label, "A1");
  EXPECT_EQ(scene_->GetSlot("A1")->filled_by, "cube-blue-01");
  EXPECT_EQ(executions_->Get("exec-1")->snapshot, Progress().snapshot);
  ASSERT_EQ(executions_->Events("exec-1")->size(), 1u);
}

TEST_F(ExecutionStoreTest, AnEventThatCannotBeStoredLeavesTheSceneAsItWas) {
  const model::Scene before = *scene_->GetScene();
  // The event's write fails after the cube was placed in the same transaction: neither is kept.
  auto recorded = scene_->RecordTasksDone({{"cube-blue-01", "A1", std::nullopt}}, [](SQLite::Database& database) {
    return ExecutionStore::WriteUpdate(database, {"exec-unknown", "running", "{}", {}}, 0, Finished());
  });
  EXPECT_EQ(recorded.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(*scene_->GetScene(), before);
  // A write that throws inside the transaction (a duplicate event index) rolls back the same way.
  ASSERT_TRUE(executions_->Update(Progress(), 0, Finished()).ok());
  recorded = scene_->RecordTasksDone({{"cube-blue-01", "A1", std::nullopt}}, [](SQLite::Database& database) {
    return ExecutionStore::WriteUpdate(database, Progress(), 0, Finished());
  });
  EXPECT_FALSE(recorded.ok());
  EXPECT_EQ(*scene_->GetScene(), before);
  EXPECT_EQ(executions_->Events("exec-1")->size(), 1u);
}

TEST_F(ExecutionStoreTest, ASceneEffectThatCannotBeRecordedStoresNoEvent) {
  ASSERT_TRUE(scene_->RecordTasksDone({{"cube-blue-02", "A1", std::nullopt}}, [](SQLite::Database&) {
                      return absl::OkStatus();
                    }).ok());
  bool event_written = false;
  auto recorded = scene_->RecordTasksDone({{"cube-blue-01", "A1", std::nullopt}}, [&](SQLite::Database& database) {
    event_written = true;
    return ExecutionStore::WriteUpdate(database, Progress(), 0, Finished());
  });
  EXPECT_EQ(recorded.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(recorded.status().message()), HasSubstr("already filled by \"cube-blue-02\""));
  EXPECT_FALSE(event_written);
  EXPECT_TRUE(executions_->Events("exec-1")->empty());
  EXPECT_EQ(scene_->GetObject("cube-blue-01")->state, model::ObjectState::kFree);
  EXPECT_EQ(scene_->RecordTasksDone({{"cube-none", "A2", std::nullopt}}, [](SQLite::Database&) {
                      return absl::OkStatus();
                    }).status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace tandem::db
