#include "db/scene_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <thread>
#include <vector>

#include "SQLiteCpp/Database.h"
#include "db/migrations.h"
#include "tests/common/scene_fixtures.h"

namespace tandem::db {
namespace {

using ::testing::HasSubstr;
using model::Object;
using model::ObjectState;
using model::Scene;

class SceneStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = std::filesystem::temp_directory_path() /
                 ("tandem-store-" + std::to_string(::getpid()) + "-" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(directory_);
    path_ = (directory_ / "scene.db").string();  // in a directory that does not exist yet
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  std::unique_ptr<SceneStore> OpenStore() {
    auto store = SceneStore::Open(path_);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? *std::move(store) : nullptr;
  }

  // The stored scene without its version, for comparison with the imported one.
  static Scene Unversioned(Scene scene) {
    scene.version = 0;
    return scene;
  }

  std::filesystem::path directory_;
  std::string path_;
};

TEST_F(SceneStoreTest, MigratesAnEmptyFileToTheLatestSchema) {
  auto store = OpenStore();
  SQLite::Database raw(path_);
  EXPECT_EQ(raw.execAndGet("PRAGMA user_version").getInt(), LatestSchemaVersion());
  EXPECT_EQ(raw.execAndGet("PRAGMA journal_mode").getString(), "wal");
  EXPECT_EQ(*store->Version(), 0);
  const Scene empty = *store->GetScene();
  EXPECT_TRUE(empty.objects.empty());
  EXPECT_TRUE(empty.slots.empty());
}

TEST_F(SceneStoreTest, RefusesADatabaseFromANewerBuild) {
  OpenStore();
  {
    SQLite::Database raw(path_, SQLite::OPEN_READWRITE);
    raw.exec("PRAGMA user_version = 99");
  }
  auto store = SceneStore::Open(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(store.status().message()), HasSubstr("schema version 99"));
}

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST_F(SceneStoreTest, RefusesANewerDatabaseBeforeChangingAnyByteOfIt) {
  OpenStore();
  {
    SQLite::Database raw(path_, SQLite::OPEN_READWRITE);
    raw.exec("PRAGMA user_version = 99");
    raw.exec("PRAGMA journal_mode = DELETE");  // a newer build's file as it sits on disk
  }
  const std::string before = FileBytes(path_);
  auto store = SceneStore::Open(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(FileBytes(path_), before);
  EXPECT_FALSE(std::filesystem::exists(path_ + "-wal"));
}

TEST_F(SceneStoreTest, RefusesAnotherApplicationsDatabaseAndLeavesItAsItWas) {
  std::filesystem::create_directories(directory_);
  {
    SQLite::Database raw(path_, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    raw.exec("CREATE TABLE customers (id INTEGER PRIMARY KEY, name TEXT)");
    raw.exec("INSERT INTO customers (name) VALUES ('acme')");
  }
  const std::string before = FileBytes(path_);
  auto store = SceneStore::Open(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(store.status().message()), HasSubstr("not a Tandem scene database"));
  EXPECT_THAT(std::string(store.status().message()), HasSubstr("\"customers\""));
  EXPECT_EQ(FileBytes(path_), before);
  EXPECT_FALSE(std::filesystem::exists(path_ + "-wal"));
  SQLite::Database raw(path_);
  EXPECT_EQ(raw.execAndGet("PRAGMA journal_mode").getString(), "delete");
  EXPECT_EQ(raw.execAndGet("PRAGMA user_version").getInt(), 0);
}

TEST_F(SceneStoreTest, RefusesAFileThatIsNotSqliteAndLeavesIt) {
  std::filesystem::create_directories(directory_);
  std::ofstream(path_, std::ios::binary) << std::string(8192, 'x');
  const std::string before = FileBytes(path_);
  auto store = SceneStore::Open(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(FileBytes(path_), before);
}

TEST_F(SceneStoreTest, MarksItsDatabaseAndAdoptsOneWrittenBeforeTheMark) {
  OpenStore();
  {
    SQLite::Database raw(path_, SQLite::OPEN_READWRITE);
    EXPECT_EQ(raw.execAndGet("PRAGMA application_id").getInt(), kApplicationId);
    raw.exec("PRAGMA application_id = 0");  // as builds before the mark left it
  }
  auto store = SceneStore::Open(path_);
  ASSERT_TRUE(store.ok()) << store.status();
  SQLite::Database raw(path_);
  EXPECT_EQ(raw.execAndGet("PRAGMA application_id").getInt(), kApplicationId);
}

TEST_F(SceneStoreTest, ImportRoundTripsTheWholeScene) {
  auto store = OpenStore();
  Scene scene = testing::SmallScene();
  scene.objects[2].state = ObjectState::kPlaced;
  scene.objects[2].slot_label = "A2";
  scene.objects[2].pose.orientation = {0, 0, std::sqrt(0.5), std::sqrt(0.5)};
  scene.obstacles.push_back({"post", model::Cylinder{0.05, 1.2}, {{1, 1, 0.6}, {}}});
  scene.obstacles.push_back({"ball", model::Sphere{0.1}, {{-1, 1, 0.6}, {}}});
  scene.guarded = true;
  scene.separation_monitoring = {0.1, 0.8, 0.25};
  const auto version = store->ImportScene(scene);
  ASSERT_TRUE(version.ok()) << version.status();
  EXPECT_EQ(*version, 1);

  Scene expected = scene;
  expected.slots[1].filled_by = "cube-orange-01";  // derived from the placed object
  std::sort(expected.obstacles.begin(), expected.obstacles.end(),
            [](const auto& a, const auto& b) { return a.id < b.id; });
  std::sort(expected.objects.begin(), expected.objects.end(),
            [](const auto& a, const auto& b) { return a.id < b.id; });
  const Scene stored = *store->GetScene();
  EXPECT_EQ(stored.version, 1);
  EXPECT_EQ(Unversioned(stored), expected);
}

TEST_F(SceneStoreTest, ASnapshotIsReadAgainOnlyWhenTheVersionMovesWhoeverMovedIt) {
  auto store = OpenStore();
  ASSERT_TRUE(store->ImportScene(testing::SmallScene()).ok());
  const Scene first = *store->GetScene();
  EXPECT_EQ(*store->GetScene(), first);
  // A change through this store, then one through another connection to the file (another process).
  ASSERT_TRUE(store->SetHumanState({{{0.2, 1.3, 0}, {}}}).ok());
  const Scene second = *store->GetScene();
  EXPECT_EQ(second.version, first.version + 1);
  EXPECT_EQ(second.human.pose.position, (model::Vector3{0.2, 1.3, 0}));
  {
    auto other = SceneStore::Open(path_);
    ASSERT_TRUE(other.ok()) << other.status();
    ASSERT_TRUE((*other)->SetHumanState({{{-0.4, 1.1, 0}, {}}}).ok());
  }
  const Scene third = *store->GetScene();
  EXPECT_EQ(third.version, second.version + 1);
  EXPECT_EQ(third.human.pose.position, (model::Vector3{-0.4, 1.1, 0}));
}

TEST_F(SceneStoreTest, ReopeningKeepsTheData) {
  const Scene scene = testing::SmallScene();
  {
    auto store = OpenStore();
    ASSERT_TRUE(store->ImportScene(scene).ok());
    ASSERT_TRUE(store->SetHumanState({{{0.2, 1.3, 0}, {}}}).ok());
  }
  auto reopened = OpenStore();
  const Scene stored = *reopened->GetScene();
  EXPECT_EQ(stored.version, 2);
  EXPECT_EQ(stored.objects.size(), scene.objects.size());
  EXPECT_EQ(stored.human.pose.position, (model::Vector3{0.2, 1.3, 0}));
}

TEST_F(SceneStoreTest, InvalidImportLeavesTheSceneAsItWas) {
  auto store = OpenStore();
  ASSERT_TRUE(store->ImportScene(testing::SmallScene()).ok());
  const Scene before = *store->GetScene();
  Scene bad = testing::SmallScene();
  bad.objects.push_back(testing::Cube("cube-blue-01", "blue", 0, 0));
  const auto result = store->ImportScene(bad);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(*store->GetScene(), before);
}

TEST_F(SceneStoreTest, InvalidSeparationMonitoringIsRefusedAndNothingIsStored) {
  auto store = OpenStore();
  ASSERT_TRUE(store->ImportScene(testing::SmallScene()).ok());
  const Scene before = *store->GetScene();
  for (double slowdown : {0.02, std::numeric_limits<double>::quiet_NaN()}) {
    SCOPED_TRACE(slowdown);
    Scene bad = testing::SmallScene();
    bad.name = "bad";
    bad.separation_monitoring.slowdown_distance_m = slowdown;
    const auto result = store->ImportScene(bad);
    EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(result.status().message()), HasSubstr("separation_monitoring.slowdown_distance_m"));
    EXPECT_EQ(*store->GetScene(), before);
  }
}

// A database written before migration 5: the tables of migrations 1 to 4, the cell row without the
// separation-monitoring columns, the executions without their start request.
TEST_F(SceneStoreTest, ASchema4DatabaseMigratesAndReadsTheDefaultSeparationMonitoring) {
  Scene scene = testing::SmallScene();
  scene.guarded = true;
  {
    auto store = OpenStore();
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->ImportScene(scene).ok());
  }
  {
    SQLite::Database raw(path_, SQLite::OPEN_READWRITE);
    std::vector<std::string> later_tables;
    SQLite::Statement tables(raw, "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT IN ('cell', "
                                  "'robot_joints', 'obstacles', 'slots', 'slot_required_tags', 'objects', "
                                  "'object_tags', 'executions', 'execution_events', 'task_durations', "
                                  "'sqlite_sequence')");
    while (tables.executeStep()) later_tables.push_back(tables.getColumn(0).getString());
    for (const std::string& table : later_tables) raw.exec("DROP TABLE " + table);
    // In reverse order: slowdown's CHECK refers to protective_distance_m.
    raw.exec("ALTER TABLE executions DROP COLUMN request");  // migration 8's
    raw.exec("ALTER TABLE cell DROP COLUMN reduced_speed_fraction; "
             "ALTER TABLE cell DROP COLUMN slowdown_distance_m; "
             "ALTER TABLE cell DROP COLUMN protective_distance_m; PRAGMA user_version = 4");
  }
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  SQLite::Database raw(path_);
  EXPECT_EQ(raw.execAndGet("PRAGMA user_version").getInt(), LatestSchemaVersion());
  const Scene stored = *store->GetScene();
  EXPECT_EQ(stored.separation_monitoring, model::SeparationMonitoring{});
  EXPECT_EQ(Unversioned(stored), scene);
}

// A failure in the middle of the write transaction (here a trigger that aborts one insert, standing in for
// a full disk or I/O error) must roll back everything the import had already written.
TEST_F(SceneStoreTest, FailureInsideTheTransactionRollsBackTheWholeImport) {
  auto store = OpenStore();
  ASSERT_TRUE(store->ImportScene(testing::SmallScene()).ok());
  const Scene before = *store->GetScene();
  {
    SQLite::Database raw(path_, SQLite::OPEN_READWRITE);
    raw.exec("CREATE TRIGGER fail_late BEFORE INSERT ON objects WHEN NEW.id = 'cube-late' "
             "BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
  }
  Scene next = testing::SmallScene();
  next.name = "next";
  next.slots.push_back(testing::SlotAt("B1", "white", 0.03, 0.55));
  next.objects.push_back(testing::Cube("cube-late", "white", 0.3, 0.86));
  const auto result = store->ImportScene(next);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInternal);
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("injected failure"));
  EXPECT_EQ(*store->GetScene(), before);
}

TEST_F(SceneStoreTest, ListsObjectsByTagsAndStateWithKeysetPages) {
  auto store = OpenStore();
  Scene scene = testing::SmallScene();
  for (int i = 3; i <= 9; ++i) scene.objects.push_back(testing::Cube("cube-blue-0" + std::to_string(i), "blue", 0.5, 0));
  scene.objects[1].state = ObjectState::kPlaced;
  scene.objects[1].slot_label = "A1";
  ASSERT_TRUE(store->ImportScene(scene).ok());

  ObjectQuery query;
  query.tags = {{"color", "blue"}};
  query.limit = 3;
  std::vector<std::string> ids;
  int pages = 0;
  for (;;) {
    auto page = store->ListObjects(query);
    ASSERT_TRUE(page.ok()) << page.status();
    ++pages;
    EXPECT_LE(page->items.size(), 3u);
    for (const auto& object : page->items) ids.push_back(object.id);
    if (!page->more) break;
    query.after_id = page->items.back().id;
  }
  EXPECT_EQ(pages, 3);
  ASSERT_EQ(ids.size(), 9u);
  EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end()));

  query = {};
  query.tags = {{"color", "blue"}};
  query.state = ObjectState::kFree;
  EXPECT_EQ(store->ListObjects(query)->items.size(), 8u);
  query.tags = {{"color", "blue"}, {"size", "large"}};
  EXPECT_TRUE(store->ListObjects(query)->items.empty());
}

TEST_F(SceneStoreTest, CreateUpdateDeleteObjects) {
  auto store = OpenStore();
  ASSERT_TRUE(store->ImportScene(testing::SmallScene()).ok());
  Object cube = testing::Cube("cube-white-01", "white", 0.2, 0.86);
  EXPECT_EQ(*store->CreateObject(cube), 2);
  EXPECT_EQ(*store->GetObject("cube-white-01"), cube);
  EXPECT_EQ(store->CreateObject(cube).status().code(), absl::StatusCode::kAlreadyExists);

  auto placed = store->UpdateObject("cube-white-01", [](Object& object) {
    object.state = ObjectState::kPlaced;
    object.slot_label = "A1";
    return absl::OkStatus();
  });
  ASSERT_TRUE(placed.ok()) << placed.status();
  EXPECT_EQ(store->GetSlot("A1")->filled_by, "cube-white-01");

  auto second = store->UpdateObject("cube-blue-01", [](Object& object) {
    object.state = ObjectState::kPlaced;
    object.slot_label = "A1";
    return absl::OkStatus();
  });
  EXPECT_EQ(second.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(second.status().message()), HasSubstr("already filled by \"cube-white-01\""));

  auto unknown_slot = store->UpdateObject("cube-blue-01", [](Object& object) {
    object.state = ObjectState::kPlaced;
    object.slot_label = "Q7";
    return absl::OkStatus();
  });
  EXPECT_EQ(unknown_slot.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(unknown_slot.status().message()), HasSubstr("\"Q7\" names no slot"));
  EXPECT_EQ(store->GetObject("cube-blue-01")->state, ObjectState::kFree);

  EXPECT_EQ(store->DeleteSlot("A1").status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(store->DeleteObject("cube-white-01").ok());
  EXPECT_EQ(store->GetObject("cube-white-01").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->DeleteObject("cube-white-01").status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(store->GetSlot("A1")->filled_by.empty());
  EXPECT_TRUE(store->DeleteSlot("A1").ok());
}

TEST_F(SceneStoreTest, FailedUpdatesChangeNothingAndKeepTheVersion) {
  auto store = OpenStore();
  ASSERT_TRUE(store->ImportScene(testing::SmallScene()).ok());
  const Scene before = *store->GetScene();
  auto renamed = store->UpdateObject("cube-blue-01", [](Object& object) {
    object.id = "cube-other";
    return absl::OkStatus();
  });
  EXPECT_EQ(renamed.status().code(), absl::StatusCode::kInvalidArgument);
  auto invalid = store->UpdateObject("cube-blue-01", [](Object& object) {
    object.size.z = -1;
    return absl::OkStatus();
  });
  EXPECT_EQ(invalid.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(*store->GetScene(), before);
}

TEST_F(SceneStoreTest, SlotsCreateUpdateAndFilter) {
  auto store = OpenStore();
  ASSERT_TRUE(store->ImportScene(testing::SmallScene()).ok());
  EXPECT_TRUE(store->CreateSlot(testing::SlotAt("B1", "white", 0.03, 0.55)).ok());
  EXPECT_EQ(store->CreateSlot(testing::SlotAt("B1", "white", 0.03, 0.55)).status().code(),
            absl::StatusCode::kAlreadyExists);
  auto moved = store->UpdateSlot("B1", [](model::Slot& slot) {
    slot.pose.position.x = 0.09;
    return absl::OkStatus();
  });
  ASSERT_TRUE(moved.ok()) << moved.status();
  EXPECT_DOUBLE_EQ(store->GetSlot("B1")->pose.position.x, 0.09);
  SlotQuery query;
  query.required_tags = {{"color", "white"}};
  auto white = store->ListSlots(query);
  ASSERT_EQ(white->items.size(), 1u);
  EXPECT_EQ(white->items[0].label, "B1");
}

TEST_F(SceneStoreTest, RobotConfigurationRoundTripsInJointOrder) {
  auto store = OpenStore();
  model::RobotConfiguration robot{{"track_joint", "elbow_joint", "a_joint"}, {0.25, -1.0, 3.0}};
  ASSERT_TRUE(store->SetRobotConfiguration(robot).ok());
  EXPECT_EQ(store->GetScene()->robot, robot);
  robot.positions.pop_back();
  EXPECT_EQ(store->SetRobotConfiguration(robot).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(SceneStoreTest, ConcurrentWritersEachGetTheirOwnVersion) {
  auto store = OpenStore();
  ASSERT_TRUE(store->ImportScene(testing::SmallScene()).ok());
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t) {
    writers.emplace_back([&store, t] {
      for (int i = 0; i < 10; ++i) {
        const std::string id = "cube-t" + std::to_string(t) + "-" + std::to_string(i);
        EXPECT_TRUE(store->CreateObject(testing::Cube(id, "blue", 0, 0)).ok());
      }
    });
  }
  for (auto& writer : writers) writer.join();
  EXPECT_EQ(*store->Version(), 41);
  EXPECT_EQ(store->GetScene()->objects.size(), 43u);
}

}  // namespace
}  // namespace tandem::db
