// Readiness distinct from liveness: while the scene database cannot be written (here: another process
// holds its write lock), the server's overall health is NOT_SERVING and writes answer UNAVAILABLE naming the
// cause, while "liveness" stays SERVING; once the database can be written again, health is SERVING again.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/loopback_http.h"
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
  const auto port_file = directory.path() / "metrics.port";
  auto server = ServerProcess::Start(
      database, directory.path() / "server.log",
      {"--readiness-interval", "0.2", "--metrics-listen", "127.0.0.1:0", "--metrics-port-file", port_file.string()});
  ASSERT_NE(server, nullptr);
  const int metrics_port = ReadPort(port_file);
  ASSERT_GT(metrics_port, 0);
  ASSERT_TRUE(ImportDataScene(server->channel(), "scenes/mosaic-4.json").ok());
  ASSERT_TRUE(Becomes(*server, "", HealthCheckResponse::SERVING));
  EXPECT_THAT(HttpGet(metrics_port, "/metrics"), ::testing::HasSubstr("\ntandem_database_writable 1\n"));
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
  EXPECT_THAT(HttpGet(metrics_port, "/metrics"), ::testing::HasSubstr("\ntandem_database_writable 0\n"));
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
  EXPECT_THAT(HttpGet(metrics_port, "/metrics"), ::testing::HasSubstr("\ntandem_database_writable 1\n"));
  v1::SetHumanStateResponse written;
  EXPECT_TRUE(scenes->SetHumanState(CallContext(10).get(), move, &written).ok());
  EXPECT_EQ(server->Stop(), 0);
}

// A volume that turns read-only under the running server, as a file system does after an error (ext4's
// errors=remount-ro, on a loop device of the test's own, its error triggered through sysfs): health is
// NOT_SERVING within two readiness intervals, writes answer UNAVAILABLE, reads still work, and what was
// acknowledged before the fault is in the file afterwards. Such a volume stays read-only until it is
// unmounted, so its recovery is the restart's (the full-volume and lock tests show recovery in place).
TEST(Readiness, AVolumeTurnedReadOnlyMakesTheServerNotReadyAndKeepsWhatItAcknowledged) {
  if (::geteuid() != 0 || !std::filesystem::exists("/dev/loop-control") ||
      !std::filesystem::exists("/usr/sbin/mkfs.ext4")) {
    GTEST_SKIP() << "needs root, loop devices and mkfs.ext4 to make a volume that turns read-only";
  }
  TemporaryDirectory directory;
  const auto image = directory.path() / "volume.img";
  const auto volume = directory.path() / "volume";
  std::filesystem::create_directories(volume);
  std::filesystem::resize_file((std::ofstream(image), image), 32 << 20);
  ASSERT_EQ(testing::Run("/usr/sbin/mkfs.ext4", {"-q", "-F", image.string()}).exit_code, 0);
  const CommandResult mounted = testing::Run("/usr/bin/mount", {"-o", "loop,errors=remount-ro", image.string(), volume.string()});
  if (mounted.exit_code != 0) GTEST_SKIP() << "cannot mount a loop device here: " << mounted.err;
  struct Unmount {
    std::filesystem::path at;
    ~Unmount() { testing::Run("/usr/bin/umount", {at.string()}); }
  } unmount{volume};
  const std::string device = testing::Run("/usr/bin/findmnt", {"-n", "-o", "SOURCE", volume.string()}).out;
  const std::string name = std::filesystem::path(device.substr(0, device.find_last_not_of('\n') + 1)).filename();
  const auto trigger = std::filesystem::path("/sys/fs/ext4") / name / "trigger_fs_error";
  if (!std::filesystem::exists(trigger)) GTEST_SKIP() << "this kernel has no " << trigger;

  const auto database = volume / "tandem.db";
  auto server = ServerProcess::Start(database, directory.path() / "server.log", {"--readiness-interval", "0.2"});
  ASSERT_NE(server, nullptr);
  ASSERT_TRUE(ImportDataScene(server->channel(), "scenes/mosaic-4.json").ok());
  ASSERT_TRUE(Becomes(*server, "", HealthCheckResponse::SERVING));
  auto scenes = v1::SceneService::NewStub(server->channel());
  v1::GetSceneResponse stored;
  ASSERT_TRUE(scenes->GetScene(CallContext(10).get(), {}, &stored).ok());
  v1::SetHumanStateRequest acknowledged;
  *acknowledged.mutable_human() = stored.scene().human();
  acknowledged.mutable_human()->mutable_pose()->mutable_position()->set_x(0.125);
  v1::SetHumanStateResponse written;
  ASSERT_TRUE(scenes->SetHumanState(CallContext(10).get(), acknowledged, &written).ok());

  std::ofstream(trigger) << "tandem readiness test";
  ASSERT_TRUE(Becomes(*server, "", HealthCheckResponse::NOT_SERVING)) << server->Log();
  EXPECT_THAT(testing::Run("/usr/bin/findmnt", {"-n", "-o", "OPTIONS", volume.string()}).out, 
              ::testing::AnyOf(::testing::StartsWith("ro,"), ::testing::HasSubstr("emergency_ro")));
  EXPECT_EQ(Health(*server, "liveness"), HealthCheckResponse::SERVING);
  ASSERT_TRUE(scenes->GetScene(CallContext(10).get(), {}, &stored).ok()) << "reads still work";
  v1::SetHumanStateRequest refused = acknowledged;
  refused.mutable_human()->mutable_pose()->mutable_position()->set_x(0.375);
  v1::SetHumanStateResponse not_written;
  const grpc::Status status = scenes->SetHumanState(CallContext(20).get(), refused, &not_written);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
  EXPECT_EQ(server->Stop(), 0);

  // The file as the volume holds it, mounted again after a check: the acknowledged write, not the refused one.
  ASSERT_EQ(testing::Run("/usr/bin/umount", {volume.string()}).exit_code, 0);
  testing::Run("/usr/sbin/e2fsck", {"-f", "-y", image.string()});
  ASSERT_EQ(testing::Run("/usr/bin/mount", {"-o", "loop", image.string(), volume.string()}).exit_code, 0);
  SQLite::Database file(database.string(), SQLite::OPEN_READONLY);
  EXPECT_DOUBLE_EQ(file.execAndGet("SELECT human_px FROM cell WHERE id = 1").getDouble(), 0.125);
}

// A volume mounted read-only (here a tmpfs of the test's own, remounted read-only once the database is on
// it): the server does not start, and says that the volume is read-only, not that SQLite cannot open a file.
TEST(Readiness, AServerOnAReadOnlyVolumeRefusesToStartNamingIt) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to mount a volume";
  TemporaryDirectory directory;
  const auto volume = directory.path() / "volume";
  std::filesystem::create_directories(volume);
  const CommandResult mounted = testing::Run("/usr/bin/mount", {"-t", "tmpfs", "-o", "size=16m", "tmpfs", volume.string()});
  if (mounted.exit_code != 0) GTEST_SKIP() << "cannot mount a tmpfs here: " << mounted.err;
  struct Unmount {
    std::filesystem::path at;
    ~Unmount() { testing::Run("/usr/bin/umount", {at.string()}); }
  } unmount{volume};
  const auto database = volume / "tandem.db";
  {
    auto server = ServerProcess::Start(database, directory.path() / "server.log");
    ASSERT_NE(server, nullptr);
    ASSERT_TRUE(ImportDataScene(server->channel(), "scenes/mosaic-4.json").ok());
    EXPECT_EQ(server->Stop(), 0);
  }
  ASSERT_EQ(testing::Run("/usr/bin/mount", {"-o", "remount,ro", volume.string()}).exit_code, 0);
  const CommandResult refused = testing::Run(TANDEM_SERVER_BIN, {"--listen", "127.0.0.1:0", "--db", database.string()});
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_THAT(refused.out + refused.err, ::testing::HasSubstr("its volume is read-only"));
  EXPECT_THAT(refused.out + refused.err, ::testing::HasSubstr(database.string()));
}

}  // namespace
}  // namespace tandem::testing
