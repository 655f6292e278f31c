// Concurrent callers of one server: four PlanActions, a writer changing the scene (the human, an object, the
// robot) and a WatchScene stream, all at once. The sanitizer builds (scripts/test --sanitize thread|address)
// run the server binary instrumented, so a data race or a memory error inside it fails this test.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

// Under TSan the server runs several times slower: calls get room.
constexpr double kCallS = 300;

class ConcurrencyTest : public ServerTest {
 protected:
  void SetUp() override {
    // All four PlanActions plan at once, however slow the build (the default cap is the core count).
    server_ = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log",
                                   {"--max-concurrent-plans", "4"});
    ASSERT_NE(server_, nullptr);
    ASSERT_TRUE(ImportDataScene(server_->channel(), "scenes/mosaic-50.json").ok());
  }
};

TEST_F(ConcurrencyTest, PlanActionsSceneWritesAndAWatcherAtOnce) {
  auto scenes = v1::SceneService::NewStub(server_->channel());
  auto planner = v1::PlannerService::NewStub(server_->channel());

  // The watcher: every change it is sent, in version order, until the writer is done.
  grpc::ClientContext watch_context;
  watch_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(static_cast<int>(kCallS)));
  auto stream = scenes->WatchScene(&watch_context, v1::WatchSceneRequest());
  std::vector<std::int64_t> seen;
  std::thread watcher([&] {
    v1::WatchSceneResponse change;
    while (stream->Read(&change)) seen.push_back(change.version());
  });

  // Four pick-and-places to different slots, capped so that each does the same work on any machine.
  const std::vector<std::string> slots = {"B2", "E3", "G4", "J5"};
  std::vector<grpc::Status> planned(slots.size());
  std::vector<v1::PlanActionResponse> plans(slots.size());
  std::vector<std::thread> planners;
  for (size_t i = 0; i < slots.size(); ++i) {
    planners.emplace_back([&, i] {
      v1::PlanActionRequest request;
      (*request.mutable_object()->mutable_tags())["color"] = "blue";
      request.set_slot_label(slots[i]);
      request.set_seed(i + 1);
      request.set_time_budget_s(60);
      request.set_max_iterations(2000);
      planned[i] = planner->PlanAction(CallContext(kCallS).get(), request, &plans[i]);
    });
  }

  // The writer: the human steps along the table, a free cube moves, the robot's stored configuration is set.
  std::atomic<int> writes{0};
  std::vector<std::int64_t> written;
  std::thread writer([&] {
    v1::GetSceneResponse stored;
    ASSERT_TRUE(scenes->GetScene(CallContext(kCallS).get(), {}, &stored).ok());
    v1::Object cube;
    for (const v1::Object& object : stored.scene().objects()) {
      const auto color = object.tags().find("color");
      if (object.state() == v1::OBJECT_STATE_FREE && color != object.tags().end() && color->second == "orange") cube = object;
    }
    ASSERT_FALSE(cube.id().empty());
    for (int round = 0; round < 5; ++round) {
      v1::SetHumanStateRequest human;
      *human.mutable_human() = stored.scene().human();
      human.mutable_human()->mutable_pose()->mutable_position()->set_x(stored.scene().human().pose().position().x() +
                                                                       0.01 * round);
      v1::SetHumanStateResponse human_set;
      ASSERT_TRUE(scenes->SetHumanState(CallContext(kCallS).get(), human, &human_set).ok());
      written.push_back(human_set.version());

      v1::UpdateObjectRequest update;
      *update.mutable_object() = cube;
      update.mutable_object()->mutable_pose()->mutable_position()->set_z(cube.pose().position().z() + 0.001 * round);
      update.mutable_update_mask()->add_paths("pose");
      v1::UpdateObjectResponse updated;
      const grpc::Status status = scenes->UpdateObject(CallContext(kCallS).get(), update, &updated);
      ASSERT_TRUE(status.ok()) << status.error_message();
      written.push_back(updated.version());

      v1::SetRobotConfigurationRequest robot;
      *robot.mutable_configuration() = stored.scene().robot();
      v1::SetRobotConfigurationResponse robot_set;
      ASSERT_TRUE(scenes->SetRobotConfiguration(CallContext(kCallS).get(), robot, &robot_set).ok());
      written.push_back(robot_set.version());
      writes += 3;
    }
  });

  writer.join();
  for (std::thread& thread : planners) thread.join();
  // Every change was published before its write returned: the watcher has them once it reads the last.
  for (int i = 0; i < 200 && !written.empty() && (seen.empty() || seen.back() < written.back()); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  watch_context.TryCancel();
  watcher.join();

  for (size_t i = 0; i < slots.size(); ++i) {
    SCOPED_TRACE(slots[i]);
    ASSERT_TRUE(planned[i].ok()) << planned[i].error_message();
    EXPECT_GT(plans[i].movements_size(), 0);
    EXPECT_GT(plans[i].cost_rad(), 0.0);
  }
  EXPECT_EQ(writes.load(), 15);
  // Versions of the writes strictly increase, and the watcher saw each of them, in order.
  for (size_t i = 1; i < written.size(); ++i) EXPECT_LT(written[i - 1], written[i]);
  for (size_t i = 1; i < seen.size(); ++i) EXPECT_LT(seen[i - 1], seen[i]);
  for (std::int64_t version : written) EXPECT_THAT(seen, ::testing::Contains(version)) << "version " << version;
  // The server still serves, and stops cleanly.
  v1::GetSceneResponse after;
  EXPECT_TRUE(scenes->GetScene(CallContext(kCallS).get(), {}, &after).ok());
  EXPECT_EQ(server_->Stop(), 0) << server_->Log();
}

}  // namespace
}  // namespace tandem::testing
