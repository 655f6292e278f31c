// The services in one process, without the gRPC transport, called from many threads at once: four
// PlanActions, a writer moving the human, readers of the scene and a subscriber of the scene hub. This is
// the concurrency of Tandem's own code (stores, world cache, planning turns, hub), fully instrumented under
// TSan (scripts/test --sanitize thread), where the transport's own handoffs, inside Debian's uninstrumented
// libgrpc, cannot be seen (see tests/tsan.supp).

#include <grpcpp/server_context.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/process/robot_durations.h"
#include "core/robot/inverse_kinematics.h"
#include "db/execution_store.h"
#include "db/scene_store.h"
#include "server/access_control.h"
#include "server/execution_service.h"
#include "server/planner_service.h"
#include "server/planning_limits.h"
#include "server/scene_change_hub.h"
#include "server/scene_service.h"
#include "server/world_cache.h"
#include "tests/common/shipped_scenes.h"

namespace tandem::server {
namespace {

// The services' shared parts, as the server wires them, over a real database file holding a shipped
// scene (removed afterwards).
class ServicesConcurrency : public ::testing::Test {
 protected:
  void Open(const std::string& scene, PlanningLimitsOptions limits_options = {}) {
    directory_ =
        std::filesystem::temp_directory_path() / ("tandem-services-" + std::to_string(::getpid()) + "-" + scene);
    std::filesystem::remove_all(directory_);
    const std::string path = (directory_ / "tandem.db").string();
    auto opened = db::SceneStore::Open(path);
    ASSERT_TRUE(opened.ok()) << opened.status();
    store = *std::move(opened);
    auto opened_executions = db::ExecutionStore::Open(path);
    ASSERT_TRUE(opened_executions.ok()) << opened_executions.status();
    executions = *std::move(opened_executions);
    ASSERT_TRUE(store->ImportScene(testing::ShippedScene(scene)).ok());
    auto loaded = robot::RobotModel::FromUrdfFile(testing::SourcePath("data/robot/ur5_track.urdf"));
    ASSERT_TRUE(loaded.ok()) << loaded.status();
    robot.emplace(*std::move(loaded));
    ik = std::make_shared<const robot::InverseKinematics>(*robot);
    scenes.emplace(*store, changes, *robot, access);
    worlds.emplace(*robot);
    limits.emplace(limits_options);
    estimates.emplace(*executions, *robot, ik, *worlds);
  }
  void TearDown() override {
    if (!directory_.empty()) std::filesystem::remove_all(directory_);
  }
  MosaicDurations Durations() {
    const RobotDurationFactory geometric = [ik = ik](const model::Scene& scene) {
      return process::RobotJointMotionDuration(ik, scene);
    };
    return MosaicDurations{geometric, *estimates};
  }

  const AccessControl access;  // off: every caller is admin
  SceneChangeHub changes;
  std::unique_ptr<db::SceneStore> store;
  std::unique_ptr<db::ExecutionStore> executions;
  std::optional<robot::RobotModel> robot;
  std::shared_ptr<const robot::InverseKinematics> ik;
  std::optional<SceneService> scenes;
  std::optional<WorldCache> worlds;
  std::optional<PlanningLimits> limits;
  std::optional<DurationEstimates> estimates;

 private:
  std::filesystem::path directory_;
};

TEST_F(ServicesConcurrency, PlanActionsWritesReadsAndASubscriberAtOnce) {
  PlanningLimitsOptions limits_options;
  limits_options.max_concurrent = 4;
  ASSERT_NO_FATAL_FAILURE(Open("mosaic-9", limits_options));
  PlannerService planner(*store, *executions, Durations(), *robot, ik, *worlds, *limits, access);

  constexpr int kWrites = 40;
  std::atomic<bool> writes_done{false};
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;

  // The subscriber: every change, in version order.
  std::vector<std::int64_t> seen;
  auto subscription = changes.Subscribe();
  threads.emplace_back([&] {
    v1::WatchSceneResponse change;
    while (static_cast<int>(seen.size()) < kWrites) {
      const auto wait = subscription->Next(std::chrono::milliseconds(500), change);
      if (wait == SceneChangeHub::Subscription::Wait::kChange) {
        seen.push_back(change.version());
      } else if (writes_done) {
        break;  // every write has been published: a missing change would have arrived by now
      }
    }
  });
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      grpc::ServerContext context;
      v1::PlanActionRequest request;
      request.mutable_object()->set_object_id("cube-blue-0" + std::to_string(1 + i % 3));
      request.set_slot_label("A" + std::to_string(1 + i % 3));
      request.set_time_budget_s(5);
      request.set_max_iterations(3000);
      request.set_seed(static_cast<std::uint64_t>(1 + i));
      v1::PlanActionResponse response;
      const grpc::Status status = planner.PlanAction(&context, &request, &response);
      if (!status.ok()) {
        ++failures;
        ADD_FAILURE() << "PlanAction " << i << ": " << status.error_message();
      }
    });
  }
  threads.emplace_back([&] {
    for (int i = 0; i < kWrites; ++i) {
      grpc::ServerContext context;
      v1::SetHumanStateRequest request;
      request.mutable_human()->mutable_pose()->mutable_position()->set_x(0.01 * (i % 10));
      request.mutable_human()->mutable_pose()->mutable_position()->set_y(1.25);
      request.mutable_human()->mutable_pose()->mutable_orientation()->set_w(1);
      v1::SetHumanStateResponse response;
      if (!scenes->SetHumanState(&context, &request, &response).ok()) ++failures;
    }
    writes_done = true;
  });
  for (int reader = 0; reader < 2; ++reader) {
    threads.emplace_back([&] {
      while (!writes_done) {
        grpc::ServerContext context;
        v1::GetSceneRequest request;
        v1::GetSceneResponse response;
        if (!scenes->GetScene(&context, &request, &response).ok()) ++failures;
        v1::ListObjectsRequest list;
        list.set_page_size(3);
        v1::ListObjectsResponse page;
        grpc::ServerContext list_context;
        if (!scenes->ListObjects(&list_context, &list, &page).ok()) ++failures;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  changes.Unsubscribe(subscription);
  EXPECT_EQ(failures.load(), 0);
  ASSERT_EQ(static_cast<int>(seen.size()), kWrites);
  for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_EQ(seen[i], seen[i - 1] + 1) << "changes out of order";
}

// ExecutionService in process: executions started (each claims the cell, plans and dispatches on the real
// clock its ticker steps), read and listed while they run, their cubes moved under them (the scene
// follower withdraws the robot's action and reopens what it must), cancelled, and evicted from memory once
// ended. Its sessions, ticker, scene follower and eviction under TSan; ConnectWorker and WatchExecution,
// streams of gRPC's own, are the integration tests'.
TEST_F(ServicesConcurrency, ExecutionsStartedReadMovedUnderAndCancelledAtOnce) {
  ASSERT_NO_FATAL_FAILURE(Open("mosaic-4"));
  ExecutionServiceOptions options;
  options.tick_s = 0.005;
  options.kept_ended_executions = 1;
  options.kept_ended_s = 0.05;
  ExecutionService service(*store, *executions, *scenes, changes, Durations(), *robot, ik, *worlds, *limits, access,
                           options);

  constexpr int kExecutions = 3;
  std::atomic<bool> done{false};
  std::atomic<int> failures{0};
  std::mutex ids_mutex;
  std::vector<std::string> ids;
  std::vector<std::thread> threads;
  threads.emplace_back([&] {
    for (int i = 0; i < kExecutions; ++i) {
      grpc::ServerContext start_context;
      v1::StartExecutionRequest start;
      start.mutable_mosaic()->set_durations_source(v1::DURATIONS_SOURCE_GEOMETRIC);
      start.set_clock(v1::CLOCK_MODE_REAL);
      start.set_seed(static_cast<std::uint64_t>(1 + i));
      v1::StartExecutionResponse started;
      const grpc::Status status = service.StartExecution(&start_context, &start, &started);
      if (!status.ok()) {
        ++failures;
        ADD_FAILURE() << "StartExecution " << i << ": " << status.error_message();
        continue;
      }
      {
        std::lock_guard lock(ids_mutex);
        ids.push_back(started.execution().id());
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));  // ticks, reads and moves meanwhile
      grpc::ServerContext cancel_context;
      v1::CancelExecutionRequest cancel;
      cancel.set_execution_id(started.execution().id());
      v1::CancelExecutionResponse cancelled;
      if (!service.CancelExecution(&cancel_context, &cancel, &cancelled).ok()) ++failures;
    }
    done = true;
  });
  for (int reader = 0; reader < 2; ++reader) {
    threads.emplace_back([&] {
      while (!done) {
        std::string latest;
        {
          std::lock_guard lock(ids_mutex);
          if (!ids.empty()) latest = ids.back();
        }
        grpc::ServerContext list_context;
        v1::ListExecutionsRequest list;
        v1::ListExecutionsResponse listed;
        if (!service.ListExecutions(&list_context, &list, &listed).ok()) ++failures;
        if (latest.empty()) continue;
        grpc::ServerContext get_context;
        v1::GetExecutionRequest get;
        get.set_execution_id(latest);
        v1::GetExecutionResponse got;
        if (!service.GetExecution(&get_context, &get, &got).ok()) ++failures;
        (void)service.running_executions();
      }
    });
  }
  threads.emplace_back([&] {
    // A cube the robot may be about to take, moved back and forth on the table.
    for (int i = 0; !done; ++i) {
      grpc::ServerContext context;
      v1::UpdateObjectRequest move;
      move.mutable_object()->set_id("cube-blue-01");
      auto* position = move.mutable_object()->mutable_pose()->mutable_position();
      const model::Object cube = *store->GetObject("cube-blue-01");
      position->set_x(cube.pose.position.x + (i % 2 == 0 ? 0.01 : -0.01));
      position->set_y(cube.pose.position.y);
      position->set_z(cube.pose.position.z);
      move.mutable_object()->mutable_pose()->mutable_orientation()->set_w(1);
      move.mutable_update_mask()->add_paths("pose");
      v1::UpdateObjectResponse moved;
      if (!scenes->UpdateObject(&context, &move, &moved).ok()) ++failures;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  ASSERT_EQ(static_cast<int>(ids.size()), kExecutions);
  for (const std::string& id : ids) {
    grpc::ServerContext context;
    v1::GetExecutionRequest get;
    get.set_execution_id(id);
    v1::GetExecutionResponse got;
    ASSERT_TRUE(service.GetExecution(&context, &get, &got).ok()) << id;
    EXPECT_EQ(got.execution().state(), v1::EXECUTION_STATE_CANCELLED) << id;
  }
  EXPECT_EQ(service.running_executions(), 0);
  // Ended ones leave memory past the cap and the age, on the next start or tick.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_LE(service.sessions_in_memory(), options.kept_ended_executions + 1);
  service.Close();
}

}  // namespace
}  // namespace tandem::server
