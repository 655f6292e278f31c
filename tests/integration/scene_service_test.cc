// SceneService over real gRPC: the tandem-server binary, a real database file, the generated C++ client.

#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <sstream>

#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

using ::testing::HasSubstr;
using google::protobuf::util::MessageDifferencer;

// Calls of this suite get 10 s unless they say otherwise.
constexpr double kCallS = 10;

class SceneServiceTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerTest::SetUp();
    if (HasFatalFailure()) return;
    stub_ = v1::SceneService::NewStub(server_->channel());
  }

  v1::ImportSceneResponse ImportFile(const std::string& file) {
    v1::ImportSceneResponse response;
    const grpc::Status status = ImportDataScene(server_->channel(), file, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response;
  }

  v1::Scene StoredScene() {
    v1::GetSceneResponse response;
    EXPECT_TRUE(stub_->GetScene(CallContext(kCallS).get(), {}, &response).ok());
    return response.scene();
  }

  std::vector<v1::Object> ListAll(const std::map<std::string, std::string>& tags, int page_size, int* pages) {
    v1::ListObjectsRequest request;
    for (const auto& [key, value] : tags) (*request.mutable_tags())[key] = value;
    request.set_page_size(page_size);
    std::vector<v1::Object> objects;
    *pages = 0;
    do {
      v1::ListObjectsResponse page;
      const grpc::Status status = stub_->ListObjects(CallContext(kCallS).get(), request, &page);
      EXPECT_TRUE(status.ok()) << status.error_message();
      if (!status.ok()) break;
      ++*pages;
      EXPECT_LE(page.objects_size(), page_size);
      objects.insert(objects.end(), page.objects().begin(), page.objects().end());
      request.set_page_token(page.next_page_token());
    } while (!request.page_token().empty() && *pages < 1000);
    return objects;
  }

  bool Serving() {
    auto health = grpc::health::v1::Health::NewStub(server_->channel());
    grpc::health::v1::HealthCheckResponse response;
    return health->Check(CallContext(kCallS).get(), {}, &response).ok() &&
           response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  }

  std::unique_ptr<v1::SceneService::Stub> stub_;
};

TEST_F(SceneServiceTest, ImportsTheFiftyCubeMosaicAndListsItInPages) {
  const auto imported = ImportFile("scenes/mosaic-50.json");
  EXPECT_EQ(imported.object_count(), 50);
  EXPECT_EQ(imported.slot_count(), 50);
  EXPECT_EQ(imported.version(), 1);

  int pages = 0;
  const auto all = ListAll({}, 7, &pages);
  EXPECT_EQ(all.size(), 50u);
  EXPECT_EQ(pages, 8);
  std::set<std::string> ids;
  for (const auto& object : all) ids.insert(object.id());
  EXPECT_EQ(ids.size(), 50u);

  EXPECT_EQ(ListAll({{"color", "blue"}}, 100, &pages).size(), 27u);
  EXPECT_EQ(ListAll({{"color", "orange"}}, 100, &pages).size(), 11u);
  EXPECT_EQ(ListAll({{"color", "white"}}, 100, &pages).size(), 12u);
  EXPECT_EQ(ListAll({{"color", "purple"}}, 100, &pages).size(), 0u);

  const v1::Scene scene = StoredScene();
  EXPECT_EQ(scene.name(), "mosaic-50");
  EXPECT_EQ(scene.slots_size(), 50);
  EXPECT_EQ(scene.robot().joint_names_size(), 7);
}

TEST_F(SceneServiceTest, EverySceneFileImports) {
  for (const char* file : {"scenes/mosaic-4.json", "scenes/mosaic-9.json", "scenes/mosaic-16.json",
                           "scenes/mosaic-50.json", "scenes/mosaic-4-all-cubes.json", "scenes/mosaic-9-all-cubes.json",
                           "scenes/mosaic-16-all-cubes.json", "cell/cell.json"}) {
    SCOPED_TRACE(file);
    ImportFile(file);
  }
}

TEST_F(SceneServiceTest, ExportedSceneReimportsUnchanged) {
  ImportFile("scenes/mosaic-16.json");
  v1::Scene exported = StoredScene();
  v1::ImportSceneRequest request;
  *request.mutable_scene() = exported;
  v1::ImportSceneResponse response;
  ASSERT_TRUE(stub_->ImportScene(CallContext(kCallS).get(), request, &response).ok());
  v1::Scene again = StoredScene();
  exported.clear_version();
  again.clear_version();
  EXPECT_TRUE(MessageDifferencer::Equals(exported, again));
}

TEST_F(SceneServiceTest, SeparationMonitoringIsStoredWithTheSceneAndDefaultsWhenUnset) {
  ImportFile("scenes/mosaic-4.json");
  v1::ImportSceneRequest request;
  *request.mutable_scene() = StoredScene();
  EXPECT_EQ(request.scene().separation_monitoring().slowdown_distance_m(), 0.30);
  v1::SeparationMonitoring* ssm = request.mutable_scene()->mutable_separation_monitoring();
  ssm->set_protective_distance_m(0.1);
  ssm->set_slowdown_distance_m(0.8);
  ssm->set_reduced_speed_fraction(0.25);
  v1::ImportSceneResponse response;
  ASSERT_TRUE(stub_->ImportScene(CallContext(kCallS).get(), request, &response).ok());
  EXPECT_TRUE(MessageDifferencer::Equals(StoredScene().separation_monitoring(), *ssm));

  request.mutable_scene()->clear_separation_monitoring();
  ASSERT_TRUE(stub_->ImportScene(CallContext(kCallS).get(), request, &response).ok());
  const v1::SeparationMonitoring defaults = StoredScene().separation_monitoring();
  EXPECT_EQ(defaults.protective_distance_m(), 0.05);
  EXPECT_EQ(defaults.slowdown_distance_m(), 0.30);
  EXPECT_EQ(defaults.reduced_speed_fraction(), 0.1);
}

// One bad request: what it sends and what the status must say.
struct BadImport {
  std::string name;
  std::string scene_json;
  grpc::StatusCode code;
  std::string message_part;
};

std::string CubeJson(const std::string& fields) {
  return R"({"id": "cube-x", "kind": "OBJECT_KIND_CUBE", "tags": {"color": "blue"},
             "size": {"x": 0.05, "y": 0.05, "z": 0.05},
             "pose": {"position": {"x": 0, "y": 0.5, "z": 0.775}})" + fields + "}";
}

TEST_F(SceneServiceTest, BadImportsAreRejectedAndLeaveTheSceneAsItWas) {
  ImportFile("scenes/mosaic-4.json");
  const v1::Scene before = StoredScene();
  const std::vector<BadImport> cases = {
      {"malformed json", R"({"name": "x", "objects": [)", grpc::StatusCode::INVALID_ARGUMENT, "scene_json"},
      {"unknown field", R"({"name": "x", "bogusField": 1})", grpc::StatusCode::INVALID_ARGUMENT, "bogusField"},
      {"duplicate ids", "{\"objects\": [" + CubeJson("") + "," + CubeJson("") + "]}",
       grpc::StatusCode::INVALID_ARGUMENT, "objects[1].id: \"cube-x\" duplicates objects[0]"},
      {"nan coordinate",
       R"({"objects": [{"id": "c", "kind": "OBJECT_KIND_CUBE", "size": {"x": 1, "y": 1, "z": 1},
                         "pose": {"position": {"x": "NaN"}}}]})",
       grpc::StatusCode::INVALID_ARGUMENT, "objects[0].pose.position.x: nan"},
      {"infinite coordinate", R"({"slots": [{"label": "A1", "pose": {"position": {"y": "-Infinity"}}}]})",
       grpc::StatusCode::INVALID_ARGUMENT, "slots[0].pose.position.y: -inf"},
      {"non-unit quaternion",
       R"({"robotBase": {"orientation": {"x": 0, "y": 0, "z": 0.5, "w": 0.5}}})",
       grpc::StatusCode::INVALID_ARGUMENT, "robot_base.orientation: quaternion (x=0, y=0, z=0.5, w=0.5) has norm"},
      {"empty tag key", "{\"objects\": [" + CubeJson(R"(, "tags": {"": "blue"})") + "]}",
       grpc::StatusCode::INVALID_ARGUMENT, "objects[0].tags: key \"\""},
      {"malformed tag value", "{\"objects\": [" + CubeJson(R"(, "tags": {"color": "light blue"})") + "]}",
       grpc::StatusCode::INVALID_ARGUMENT, "objects[0].tags[color]: \"light blue\""},
      {"unknown slot label", "{\"objects\": [" + CubeJson(R"(, "state": "OBJECT_STATE_PLACED", "slotLabel": "Z9")") + "]}",
       grpc::StatusCode::INVALID_ARGUMENT, "objects[0].slot_label: \"Z9\" names no slot"},
      {"unknown enum number", "{\"objects\": [" + CubeJson(R"(, "kind": 42)") + "]}",
       grpc::StatusCode::INVALID_ARGUMENT, "objects[0].kind: unknown enum value 42"},
      {"malformed slot label", R"({"slots": [{"label": "a-1"}]})", grpc::StatusCode::INVALID_ARGUMENT,
       "slots[0].label: \"a-1\""},
      // Physical ranges: nothing FCL cannot handle, nothing the robot cannot take, is ever stored.
      {"giant cube", R"({"objects": [{"id": "c", "kind": "OBJECT_KIND_CUBE", "size": {"x": 1e200, "y": 1, "z": 1}}]})",
       grpc::StatusCode::INVALID_ARGUMENT, "objects[0].size.x: 1e+200 must be a length > 0 and <= 20 m"},
      {"far position", R"({"human": {"pose": {"position": {"x": 1e308}}}})", grpc::StatusCode::INVALID_ARGUMENT,
       "human.pose.position.x: 1e+308 m is not a coordinate within 100 m"},
      {"unknown joint", R"({"robot": {"jointNames": ["elbow"], "positions": [0]}})", grpc::StatusCode::INVALID_ARGUMENT,
       "scene.robot"},
      {"slowdown within the protective distance",
       R"({"separationMonitoring": {"protectiveDistanceM": 0.05, "slowdownDistanceM": 0.02,
                                     "reducedSpeedFraction": 0.1}})",
       grpc::StatusCode::INVALID_ARGUMENT,
       "separation_monitoring.slowdown_distance_m: 0.02 m must exceed protective_distance_m 0.05 m"},
      {"nan slowdown distance",
       R"({"separationMonitoring": {"protectiveDistanceM": 0.05, "slowdownDistanceM": "NaN",
                                     "reducedSpeedFraction": 0.1}})",
       grpc::StatusCode::INVALID_ARGUMENT, "separation_monitoring.slowdown_distance_m: nan"},
      {"joint beyond its limit",
       R"({"robot": {"jointNames": ["track_joint", "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                     "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"],
                     "positions": [0, 0, -1.5708, 9, -1.5708, -1.5708, 0]}})",
       grpc::StatusCode::INVALID_ARGUMENT, "elbow_joint"},
  };
  for (const auto& bad : cases) {
    SCOPED_TRACE(bad.name);
    v1::ImportSceneRequest request;
    request.set_scene_json(bad.scene_json);
    v1::ImportSceneResponse response;
    const grpc::Status status = stub_->ImportScene(CallContext(kCallS).get(), request, &response);
    EXPECT_EQ(status.error_code(), bad.code) << status.error_message();
    EXPECT_THAT(status.error_message(), HasSubstr(bad.message_part));
    EXPECT_TRUE(MessageDifferencer::Equals(StoredScene(), before));
  }
  v1::ImportSceneResponse response;
  EXPECT_EQ(stub_->ImportScene(CallContext(kCallS).get(), {}, &response).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(Serving());
}

TEST_F(SceneServiceTest, OversizeMessageIsRejectedAndTheServerKeepsServing) {
  ImportFile("scenes/mosaic-4.json");
  v1::ImportSceneRequest request;
  request.set_scene_json(std::string(17 * 1024 * 1024, ' ') + "{}");  // over the 16 MiB default
  v1::ImportSceneResponse response;
  const grpc::Status status = stub_->ImportScene(CallContext(30).get(), request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
  EXPECT_THAT(status.error_message(), HasSubstr("larger than max"));
  EXPECT_TRUE(Serving());
  EXPECT_EQ(StoredScene().objects_size(), 4);
}

TEST(SceneSizeCap, TheStoredSceneNeverOutgrowsWhatGetSceneCanSend) {
  // --max-message-bytes 65536: the stored scene holds at most 32768 bytes.
  TemporaryDirectory directory;
  auto server = ServerProcess::Start(directory.path() / "tandem.db", directory.path() / "server.log",
                                     {"--max-message-bytes", "65536"});
  ASSERT_NE(server, nullptr);
  auto stub = v1::SceneService::NewStub(server->channel());
  ASSERT_TRUE(ImportDataScene(server->channel(), "scenes/mosaic-4.json").ok());
  grpc::Status refused;
  int created = 0;
  for (int i = 0; i < 1000 && refused.ok(); ++i) {
    v1::CreateObjectRequest create;
    auto* cube = create.mutable_object();
    cube->set_id("cube-heavy-" + std::to_string(i));
    cube->set_kind(v1::OBJECT_KIND_CUBE);
    for (int t = 0; t < 32; ++t) (*cube->mutable_tags())["tag_" + std::to_string(t)] = std::string(64, 'v');
    cube->mutable_size()->set_x(0.05);
    cube->mutable_size()->set_y(0.05);
    cube->mutable_size()->set_z(0.05);
    cube->mutable_pose()->mutable_position()->set_y(0.5);
    cube->mutable_pose()->mutable_orientation()->set_w(1);
    v1::CreateObjectResponse response;
    refused = stub->CreateObject(CallContext(kCallS).get(), create, &response);
    if (refused.ok()) ++created;
  }
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  EXPECT_THAT(refused.error_message(), HasSubstr("32768 bytes"));
  EXPECT_GT(created, 3);
  // Everyone can still read the whole scene.
  v1::GetSceneResponse scene;
  const grpc::Status read = stub->GetScene(CallContext(kCallS).get(), {}, &scene);
  ASSERT_TRUE(read.ok()) << read.error_message();
  EXPECT_EQ(scene.scene().objects_size(), 4 + created);
  EXPECT_LE(scene.scene().ByteSizeLong(), 32768u);
  // And an import larger than the cap is refused whole.
  v1::ImportSceneRequest import;
  *import.mutable_scene() = scene.scene();
  for (int i = 0; i < 20; ++i) *import.mutable_scene()->add_objects() = scene.scene().objects(4);
  for (int i = 0; i < 20; ++i) import.mutable_scene()->mutable_objects(scene.scene().objects_size() + i)->set_id("copy-" + std::to_string(i));
  v1::ImportSceneResponse imported;
  EXPECT_EQ(stub->ImportScene(CallContext(kCallS).get(), import, &imported).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(server->Stop(), 0);
}

TEST_F(SceneServiceTest, ObjectsCanBeCreatedUpdatedByMaskAndDeleted) {
  ImportFile("scenes/mosaic-4.json");
  v1::CreateObjectRequest create;
  auto* cube = create.mutable_object();
  cube->set_id("cube-extra");
  cube->set_kind(v1::OBJECT_KIND_CUBE);
  (*cube->mutable_tags())["color"] = "blue";
  cube->mutable_size()->set_x(0.05);
  cube->mutable_size()->set_y(0.05);
  cube->mutable_size()->set_z(0.05);
  cube->mutable_pose()->mutable_position()->set_y(0.5);
  v1::CreateObjectResponse created;
  ASSERT_TRUE(stub_->CreateObject(CallContext(kCallS).get(), create, &created).ok());
  EXPECT_EQ(created.object().state(), v1::OBJECT_STATE_FREE);
  EXPECT_EQ(stub_->CreateObject(CallContext(kCallS).get(), create, &created).error_code(), grpc::StatusCode::ALREADY_EXISTS);

  // Place it in A1 by mask: only state and slot_label change, the pose stays.
  v1::UpdateObjectRequest update;
  update.mutable_object()->set_id("cube-extra");
  update.mutable_object()->set_state(v1::OBJECT_STATE_PLACED);
  update.mutable_object()->set_slot_label("A1");
  update.mutable_update_mask()->add_paths("state");
  update.mutable_update_mask()->add_paths("slot_label");
  v1::UpdateObjectResponse updated;
  const grpc::Status placed = stub_->UpdateObject(CallContext(kCallS).get(), update, &updated);
  ASSERT_TRUE(placed.ok()) << placed.error_message();
  EXPECT_EQ(updated.object().slot_label(), "A1");
  EXPECT_DOUBLE_EQ(updated.object().pose().position().y(), 0.5);
  EXPECT_EQ(updated.object().tags().at("color"), "blue");

  v1::GetSlotRequest get_slot;
  get_slot.set_label("A1");
  v1::GetSlotResponse slot;
  ASSERT_TRUE(stub_->GetSlot(CallContext(kCallS).get(), get_slot, &slot).ok());
  EXPECT_EQ(slot.slot().filled_by(), "cube-extra");

  update.mutable_update_mask()->add_paths("colour");
  const grpc::Status bad_mask = stub_->UpdateObject(CallContext(kCallS).get(), update, &updated);
  EXPECT_EQ(bad_mask.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(bad_mask.error_message(), HasSubstr("update_mask.paths[2]: \"colour\""));

  v1::DeleteSlotRequest delete_slot;
  delete_slot.set_label("A1");
  v1::DeleteSlotResponse deleted_slot;
  const grpc::Status filled = stub_->DeleteSlot(CallContext(kCallS).get(), delete_slot, &deleted_slot);
  EXPECT_EQ(filled.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(filled.error_message(), HasSubstr("filled by \"cube-extra\""));

  v1::DeleteObjectRequest remove;
  remove.set_id("cube-extra");
  v1::DeleteObjectResponse removed;
  EXPECT_TRUE(stub_->DeleteObject(CallContext(kCallS).get(), remove, &removed).ok());
  v1::GetObjectRequest get;
  get.set_id("cube-extra");
  v1::GetObjectResponse got;
  const grpc::Status gone = stub_->GetObject(CallContext(kCallS).get(), get, &got);
  EXPECT_EQ(gone.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(gone.error_message(), HasSubstr("\"cube-extra\""));
}

TEST_F(SceneServiceTest, RequestFieldsAreValidatedWithTheirNames) {
  ImportFile("scenes/mosaic-4.json");
  v1::ListObjectsRequest list;
  list.set_page_token("not-a-token");
  v1::ListObjectsResponse listed;
  grpc::Status status = stub_->ListObjects(CallContext(kCallS).get(), list, &listed);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("page_token: \"not-a-token\""));

  list.Clear();
  list.set_page_size(-5);
  status = stub_->ListObjects(CallContext(kCallS).get(), list, &listed);
  EXPECT_THAT(status.error_message(), HasSubstr("page_size: -5"));

  list.Clear();
  (*list.mutable_tags())["Color"] = "blue";
  status = stub_->ListObjects(CallContext(kCallS).get(), list, &listed);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("tags: key \"Color\""));

  v1::GetSlotRequest get_slot;
  get_slot.set_label("Q9");
  v1::GetSlotResponse slot;
  status = stub_->GetSlot(CallContext(kCallS).get(), get_slot, &slot);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(status.error_message(), HasSubstr("slot \"Q9\" not found"));

  v1::SetRobotConfigurationRequest robot;
  robot.mutable_configuration()->add_joint_names("track_joint");
  v1::SetRobotConfigurationResponse robot_response;
  status = stub_->SetRobotConfiguration(CallContext(kCallS).get(), robot, &robot_response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("configuration: 1 joint_names but 0 positions"));
  // Within the robot's limits, or not stored.
  v1::SetRobotConfigurationRequest beyond;
  for (const char* joint : {"track_joint", "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
                            "wrist_2_joint", "wrist_3_joint"}) {
    beyond.mutable_configuration()->add_joint_names(joint);
    beyond.mutable_configuration()->add_positions(std::string(joint) == "track_joint" ? 5.0 : 0.0);
  }
  status = stub_->SetRobotConfiguration(CallContext(kCallS).get(), beyond, &robot_response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("track_joint"));
  EXPECT_TRUE(Serving());
}

TEST_F(SceneServiceTest, WhatACallerSentCannotForgeALogLineOrOutgrowItsMessage) {
  v1::ListObjectsRequest request;
  request.set_page_token("abc\nFORGED log line\n" + std::string(5000, 'x'));
  v1::ListObjectsResponse response;
  const grpc::Status status = stub_->ListObjects(CallContext(kCallS).get(), request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("page_token: \"abc\\x0aFORGED log line"));
  EXPECT_LT(status.error_message().size(), 400u);
  v1::ListObjectsRequest many_tags;
  for (int i = 0; i < 1000; ++i) (*many_tags.mutable_tags())["k" + std::to_string(i)] = "v";
  const grpc::Status filtered = stub_->ListObjects(CallContext(kCallS).get(), many_tags, &response);
  EXPECT_EQ(filtered.error_code(), grpc::StatusCode::INVALID_ARGUMENT);  // once INTERNAL, from SQLite
  EXPECT_THAT(filtered.error_message(), HasSubstr("tags: 1000 tags; a filter takes at most 16"));
  std::istringstream log(server_->Log());
  for (std::string line; std::getline(log, line);) EXPECT_NE(line.rfind("FORGED", 0), 0u) << line;
  EXPECT_TRUE(Serving());
}

TEST_F(SceneServiceTest, WatchStreamsCommittedChangesInVersionOrder) {
  ImportFile("scenes/mosaic-4.json");
  grpc::ClientContext watch_context;
  auto reader = stub_->WatchScene(&watch_context, {});
  reader->WaitForInitialMetadata();  // subscribed from here on

  v1::SetHumanStateRequest human;
  human.mutable_human()->mutable_pose()->mutable_position()->set_x(0.3);
  v1::SetHumanStateResponse human_response;
  ASSERT_TRUE(stub_->SetHumanState(CallContext(kCallS).get(), human, &human_response).ok());
  v1::DeleteObjectRequest remove;
  remove.set_id("cube-blue-01");
  v1::DeleteObjectResponse removed;
  ASSERT_TRUE(stub_->DeleteObject(CallContext(kCallS).get(), remove, &removed).ok());
  v1::DeleteObjectResponse failed;
  ASSERT_FALSE(stub_->DeleteObject(CallContext(kCallS).get(), remove, &failed).ok());  // not published: nothing changed
  ImportFile("scenes/mosaic-9.json");

  v1::WatchSceneResponse change;
  ASSERT_TRUE(reader->Read(&change));
  EXPECT_EQ(change.kind(), v1::SCENE_CHANGE_KIND_HUMAN_MOVED);
  EXPECT_EQ(change.version(), human_response.version());
  EXPECT_DOUBLE_EQ(change.human().pose().position().x(), 0.3);
  ASSERT_TRUE(reader->Read(&change));
  EXPECT_EQ(change.kind(), v1::SCENE_CHANGE_KIND_OBJECT_DELETED);
  EXPECT_EQ(change.subject(), "cube-blue-01");
  EXPECT_EQ(change.version(), removed.version());
  ASSERT_TRUE(reader->Read(&change));
  EXPECT_EQ(change.kind(), v1::SCENE_CHANGE_KIND_IMPORTED);
  EXPECT_EQ(change.version(), removed.version() + 1);

  watch_context.TryCancel();
  while (reader->Read(&change)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
}

TEST_F(SceneServiceTest, ConcurrentReadersAndWritersSeeConsistentScenes) {
  ImportFile("scenes/mosaic-50.json");
  std::atomic<bool> failed{false};
  std::thread reader([&] {
    for (int i = 0; i < 30; ++i) {
      v1::GetSceneResponse response;
      if (!stub_->GetScene(CallContext(kCallS).get(), {}, &response).ok()) failed = true;
      const int objects = response.scene().objects_size();
      if (objects != 50 && objects != 16) failed = true;  // always one whole scene, never a mixture
    }
  });
  for (int i = 0; i < 10; ++i) ImportFile(i % 2 ? "scenes/mosaic-50.json" : "scenes/mosaic-16.json");
  reader.join();
  EXPECT_FALSE(failed);
}

}  // namespace
}  // namespace tandem::testing
