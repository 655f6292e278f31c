// Readiness distinct from liveness: while the scene database cannot be written (here: another process
// holds its write lock), the server's overall health is NOT_SERVING and writes answer UNAVAILABLE naming the
// cause, while "liveness" stays SERVING; once the database can be written again, health is SERVING again.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

using grpc::health::v1::HealthCheckResponse;

HealthCheckResponse::ServingStatus Health(ServerProcess& server, const std::string& service) {
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  HealthCheckResponse response;
  const grpc::Status status = grpc::health::v1::Health::NewStub(server.channel())->Check(CallContext(10).get(), request, &response);
  return status.ok() ? response.status() : HealthCheckResponse::UNKNOWN;
}

// Polls `service`'s status until it is `wanted` (the monitor probes every 0.2 s; a probe blocked by the lock
// waits out the store's busy timeout of 5 s first).
bool Becomes(ServerProcess& server, const std::string& service, HealthCheckResponse::ServingStatus wanted) {
  for (int i = 0; i < 300; ++i) {
    if (Health(server, service) == wanted) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

TEST(Readiness, AServerWhoseDatabaseCannotBeWrittenIsNotReadyButAlive) {
  TemporaryDirectory directory;
  const auto database = directory.path() / "tandem.db";
  auto server = ServerProcess::Start(database, directory.path() / "server.log", {"--readiness-interval", "0.2"});
  ASSERT_NE(server, nullptr);
  ASSERT_TRUE(ImportDataScene(server->channel(), "scenes/mosaic-4.json").ok());
  EXPECT_EQ(Health(*server, ""), HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(*server, "liveness"), HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(*server, "tandem.v1.SceneService"), HealthCheckResponse::SERVING);

  auto scenes = v1::SceneService::NewStub(server->channel());
  v1::GetSceneResponse stored;
  ASSERT_TRUE(scenes->GetScene(CallContext(10).get(), {}, &stored).ok());
  v1::SetHumanStateRequest move;
  *move.mutable_human() = stored.scene().human();
  {
    // Another process takes the database's write lock and keeps it.
    SQLite::Database other(database.string(), SQLite::OPEN_READWRITE);
    other.exec("BEGIN EXCLUSIVE");
    ASSERT_TRUE(Becomes(*server, "", HealthCheckResponse::NOT_SERVING)) << server->Log();
    EXPECT_EQ(Health(*server, "tandem.v1.PlannerService"), HealthCheckResponse::NOT_SERVING);
    EXPECT_EQ(Health(*server, "liveness"), HealthCheckResponse::SERVING);
    // A write waits out the busy timeout and names the cause; reads meanwhile do not wait behind it.
    using Clock = std::chrono::steady_clock;
    Clock::time_point write_returned;
    grpc::Status status;
    std::thread write([&] {
      v1::SetHumanStateResponse refused;
      status = scenes->SetHumanState(CallContext(20).get(), move, &refused);
      write_returned = Clock::now();
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the write is waiting for the lock
    std::vector<Clock::time_point> reads;
    for (int i = 0; i < 3; ++i) {
      v1::GetSceneResponse read;
      EXPECT_TRUE(scenes->GetScene(CallContext(10).get(), {}, &read).ok());
      v1::ListObjectsResponse listed;
      EXPECT_TRUE(scenes->ListObjects(CallContext(10).get(), {}, &listed).ok());
      reads.push_back(Clock::now());
    }
    write.join();
    for (const Clock::time_point& read : reads) EXPECT_LT(read, write_returned) << "a read waited behind the write";
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
    EXPECT_THAT(status.error_message(), ::testing::HasSubstr("busy"));
    other.exec("ROLLBACK");
  }
  ASSERT_TRUE(Becomes(*server, "", HealthCheckResponse::SERVING)) << server->Log();
  EXPECT_EQ(Health(*server, "tandem.v1.SceneService"), HealthCheckResponse::SERVING);
  v1::SetHumanStateResponse written;
  EXPECT_TRUE(scenes->SetHumanState(CallContext(10).get(), move, &written).ok());
  EXPECT_THAT(server->Log(), ::testing::HasSubstr("not ready (health NOT_SERVING)"));
  EXPECT_EQ(server->Stop(), 0);
}

// A full volume, made here by a file-size limit on the running server (prlimit): its probe writes (a
// rolled-back one would not), so health goes NOT_SERVING, writes answer UNAVAILABLE, and both recover once
// the limit is lifted.
TEST(Readiness, AFullVolumeMakesTheServerNotReadyUntilItHasRoomAgain) {
  TemporaryDirectory directory;
  const auto database = directory.path() / "tandem.db";
  auto server = ServerProcess::Start(database, directory.path() / "server.log", {"--readiness-interval", "0.2"});
  ASSERT_NE(server, nullptr);
  ASSERT_TRUE(ImportDataScene(server->channel(), "scenes/mosaic-4.json").ok());
  ASSERT_TRUE(Becomes(*server, "", HealthCheckResponse::SERVING));
  std::uintmax_t largest = 0;
  for (const char* suffix : {"", "-wal", "-shm"}) {
    std::error_code ignored;
    largest = std::max(largest, std::filesystem::file_size(database.string() + suffix, ignored) + 0);
  }
  // No file of the database may grow past what it holds now (the soft limit: the test may lift it again).
  const std::string pid = std::to_string(server->pid());
  ASSERT_EQ(testing::Run("/usr/bin/prlimit", {"--pid", pid, "--fsize=" + std::to_string(largest) + ":unlimited"}).exit_code, 0);
  ASSERT_TRUE(Becomes(*server, "", HealthCheckResponse::NOT_SERVING)) << server->Log();
  EXPECT_EQ(Health(*server, "liveness"), HealthCheckResponse::SERVING);
  auto scenes = v1::SceneService::NewStub(server->channel());
  v1::GetSceneResponse stored;
  ASSERT_TRUE(scenes->GetScene(CallContext(10).get(), {}, &stored).ok()) << "reads still work";
  v1::SetHumanStateRequest move;
  *move.mutable_human() = stored.scene().human();
  move.mutable_human()->mutable_pose()->mutable_position()->set_x(stored.scene().human().pose().position().x() + 0.1);
  v1::SetHumanStateResponse refused;
  const grpc::Status status = scenes->SetHumanState(CallContext(20).get(), move, &refused);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();

  ASSERT_EQ(testing::Run("/usr/bin/prlimit", {"--pid", pid, "--fsize=unlimited:unlimited"}).exit_code, 0);
  ASSERT_TRUE(Becomes(*server, "", HealthCheckResponse::SERVING)) << server->Log();
  v1::SetHumanStateResponse written;
  EXPECT_TRUE(scenes->SetHumanState(CallContext(10).get(), move, &written).ok());
  EXPECT_EQ(server->Stop(), 0);
}

}  // namespace
}  // namespace tandem::testing
