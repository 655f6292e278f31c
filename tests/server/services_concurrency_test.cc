// The services in one process, without the gRPC transport, called from many threads at once: four
// PlanActions, a writer moving the human, readers of the scene and a subscriber of the scene hub. This is
// the concurrency of Tandem's own code (stores, world cache, planning turns, hub), fully instrumented under
// TSan (scripts/test --sanitize thread), where the transport's own handoffs, inside Debian's uninstrumented
// libgrpc, cannot be seen (see tests/tsan.supp).

#include <grpcpp/server_context.h>
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <memory>
#include <thread>
#include <vector>

#include "core/process/robot_durations.h"
#include "core/robot/inverse_kinematics.h"
#include "db/execution_store.h"
#include "db/scene_store.h"
#include "server/access_control.h"
#include "server/planner_service.h"
#include "server/planning_limits.h"
#include "server/scene_change_hub.h"
#include "server/scene_service.h"
#include "server/world_cache.h"
#include "tests/common/shipped_scenes.h"

namespace tandem::server {
namespace {

TEST(ServicesConcurrency, PlanActionsWritesReadsAndASubscriberAtOnce) {
  const std::filesystem::path directory =
      std::filesystem::temp_directory_path() / ("tandem-services-" + std::to_string(::getpid()));
  std::filesystem::remove_all(directory);
  const std::string path = (directory / "tandem.db").string();
  auto store = db::SceneStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status();
  auto executions = db::ExecutionStore::Open(path);
  ASSERT_TRUE(executions.ok()) << executions.status();
  ASSERT_TRUE((*store)->ImportScene(testing::ShippedScene("mosaic-9")).ok());
  auto robot = robot::RobotModel::FromUrdfFile(testing::SourcePath("data/robot/ur5_track.urdf"));
  ASSERT_TRUE(robot.ok()) << robot.status();
  auto ik = std::make_shared<const robot::InverseKinematics>(*robot);
  const AccessControl access;  // off: every caller is admin
  SceneChangeHub changes;
  SceneService scenes(**store, changes, *robot, access);
  WorldCache worlds(*robot);
  PlanningLimitsOptions limits_options;
  limits_options.max_concurrent = 4;
  PlanningLimits limits(limits_options);
  const RobotDurationFactory geometric = [ik](const model::Scene& scene) {
    return process::RobotJointMotionDuration(ik, scene);
  };
  DurationEstimates estimates(**executions, *robot, ik, worlds);
  PlannerService planner(**store, **executions, MosaicDurations{geometric, estimates}, *robot, ik, worlds, limits, access);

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
      if (!scenes.SetHumanState(&context, &request, &response).ok()) ++failures;
    }
    writes_done = true;
  });
  for (int reader = 0; reader < 2; ++reader) {
    threads.emplace_back([&] {
      while (!writes_done) {
        grpc::ServerContext context;
        v1::GetSceneRequest request;
        v1::GetSceneResponse response;
        if (!scenes.GetScene(&context, &request, &response).ok()) ++failures;
        v1::ListObjectsRequest list;
        list.set_page_size(3);
        v1::ListObjectsResponse page;
        grpc::ServerContext list_context;
        if (!scenes.ListObjects(&list_context, &list, &page).ok()) ++failures;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  changes.Unsubscribe(subscription);
  EXPECT_EQ(failures.load(), 0);
  ASSERT_EQ(static_cast<int>(seen.size()), kWrites);
  for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_EQ(seen[i], seen[i - 1] + 1) << "changes out of order";
  std::filesystem::remove_all(directory);
}

}  // namespace
}  // namespace tandem::server
