// Readiness distinct from liveness: while the scene database cannot be written (here: another process
// holds its write lock), the server's overall health is NOT_SERVING and writes answer UNAVAILABLE naming the
// cause, while "liveness" stays SERVING; once the database can be written again, health is SERVING again.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <chrono>
#include <string>
#include <thread>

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
    // Reads still work; a write waits out the busy timeout and names the cause.
    v1::GetSceneResponse read;
    EXPECT_TRUE(scenes->GetScene(CallContext(10).get(), {}, &read).ok());
    v1::SetHumanStateResponse refused;
    const grpc::Status status = scenes->SetHumanState(CallContext(20).get(), move, &refused);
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

}  // namespace
}  // namespace tandem::testing
