// Durability and shutdown of the real server process: data (an execution's initial plan too) survives a
// graceful restart and a kill -9 right after a committed import, and an online backup restores as another
// server's database; SIGTERM ends open watch streams and exits cleanly.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <set>
#include <thread>

#include "server/access_control.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/server_process.h"
#include "tests/integration/worker_stream.h"

namespace tandem::testing {
namespace {

using ::testing::HasSubstr;

// Calls of this suite get 10 s unless they say otherwise.
constexpr double kCallS = 10;

int ImportFile(ServerProcess& server, const std::string& file) {
  v1::ImportSceneResponse response;
  const grpc::Status status = ImportDataScene(server.channel(), file, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return response.object_count();
}

v1::Scene StoredScene(ServerProcess& server) {
  auto stub = v1::SceneService::NewStub(server.channel());
  v1::GetSceneResponse response;
  const grpc::Status status = stub->GetScene(CallContext(kCallS).get(), {}, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return response.scene();
}

class RestartTest : public ::testing::Test {
 protected:
  std::unique_ptr<ServerProcess> Start() {
    return ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log");
  }
  TemporaryDirectory directory_;
};

TEST_F(RestartTest, DataSurvivesAGracefulRestart) {
  auto server = Start();
  ASSERT_NE(server, nullptr);
  ASSERT_EQ(ImportFile(*server, "scenes/mosaic-50.json"), 50);
  EXPECT_EQ(server->Stop(), 0);
  EXPECT_THAT(server->Log(), ::testing::HasSubstr("tandem-server stopped"));

  auto restarted = Start();
  ASSERT_NE(restarted, nullptr);
  const v1::Scene scene = StoredScene(*restarted);
  EXPECT_EQ(scene.objects_size(), 50);
  EXPECT_EQ(scene.slots_size(), 50);
  EXPECT_EQ(scene.version(), 1);
}

TEST_F(RestartTest, AnOnlineBackupRestoresTheSceneAndTheExecutions) {
  auto server = Start();
  ASSERT_NE(server, nullptr);
  ASSERT_EQ(ImportFile(*server, "scenes/mosaic-9.json"), 9);
  v1::StartExecutionResponse started;
  ASSERT_TRUE(StartMosaicExecution(server->channel(), 1, v1::CLOCK_MODE_VIRTUAL, &started).ok());
  const std::filesystem::path backup = directory_.path() / "backup.db";
  const CommandResult result = RunCli({"--server", server->address(), "admin", "backup", backup.string()});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, ::testing::HasSubstr("backed up scene version 1"));
  EXPECT_FALSE(std::filesystem::exists(backup.string() + ".partial"));
  // The copy is a plain database file beside nothing: no -wal needed, none of the server's temporaries left.
  for (const auto& entry : std::filesystem::directory_iterator(directory_.path())) {
    EXPECT_EQ(entry.path().string().find(".backup-"), std::string::npos) << entry.path();
  }
  EXPECT_EQ(server->Stop(), 0);

  // Restore: the copy as another server's --db.
  auto restored = ServerProcess::Start(backup, directory_.path() / "restored.log");
  ASSERT_NE(restored, nullptr);
  const v1::Scene scene = StoredScene(*restored);
  EXPECT_EQ(scene.objects_size(), 9);
  EXPECT_EQ(scene.version(), 1);
  v1::GetExecutionRequest request;
  request.set_execution_id(started.execution().id());
  v1::GetExecutionResponse execution;
  const grpc::Status status =
      v1::ExecutionService::NewStub(restored->channel())->GetExecution(CallContext(kCallS).get(), request, &execution);
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(execution.execution().id(), started.execution().id());
  EXPECT_EQ(restored->Stop(), 0);
}

// The plan an execution started with is part of its stored snapshot: planned against executed can be read
// after a restart.
TEST_F(RestartTest, AnExecutionsInitialPlanSurvivesARestart) {
  auto server = Start();
  ASSERT_NE(server, nullptr);
  ASSERT_EQ(ImportFile(*server, "scenes/mosaic-9.json"), 9);
  v1::StartExecutionResponse started;
  ASSERT_TRUE(StartMosaicExecution(server->channel(), 1, v1::CLOCK_MODE_VIRTUAL, &started).ok());
  const v1::ProcessPlan& plan = started.execution().plan();
  ASSERT_GT(plan.objectives().makespan_s(), 0.0);
  EXPECT_EQ(server->Stop(), 0);

  auto restarted = Start();
  ASSERT_NE(restarted, nullptr);
  v1::GetExecutionRequest request;
  request.set_execution_id(started.execution().id());
  v1::GetExecutionResponse got;
  const grpc::Status status =
      v1::ExecutionService::NewStub(restarted->channel())->GetExecution(CallContext(kCallS).get(), request, &got);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const v1::Execution& execution = got.execution();
  EXPECT_EQ(execution.state(), v1::EXECUTION_STATE_INTERRUPTED);
  EXPECT_DOUBLE_EQ(execution.initial_plan().objectives().makespan_s(), plan.objectives().makespan_s());
  EXPECT_DOUBLE_EQ(execution.metrics().planned_makespan_s(), plan.objectives().makespan_s());
  ASSERT_EQ(execution.initial_plan().timelines_size(), plan.timelines_size());
  for (int i = 0; i < plan.timelines_size(); ++i) {
    EXPECT_EQ(execution.initial_plan().timelines(i).tokens_size(), plan.timelines(i).tokens_size()) << i;
  }
  EXPECT_EQ(restarted->Stop(), 0);
}

// kill -9 during a mosaic execution, after the robot finished one task: the restarted server reports it
// INTERRUPTED, and ResumeExecution continues it under its id. Its done tasks stay done (their cubes in their
// slots), the rest is planned anew from where its time stood, and the simulated cell joining it fills the
// mosaic, each slot once. A cube left GRASPED holds the resume back, and a resumed execution cannot be
// resumed again.
TEST_F(RestartTest, AnExecutionInterruptedByKillDashNineIsResumedAndFillsTheMosaic) {
  auto server = Start();
  ASSERT_NE(server, nullptr);
  ASSERT_EQ(ImportFile(*server, "scenes/mosaic-4.json"), 4);
  v1::StartExecutionResponse started;
  ASSERT_TRUE(StartMosaicExecution(server->channel(), 1, v1::CLOCK_MODE_VIRTUAL, &started).ok());
  const std::string id = started.execution().id();
  std::set<std::string> done;  // the tasks done before the kill
  std::string held_cube;       // the robot's when the server was killed
  double done_at = 0.0;        // the execution's time when the last of them ended
  {
    auto executions = v1::ExecutionService::NewStub(server->channel());
    Worker robot(*executions, id, "robot");
    Worker human(*executions, id, "human");
    std::uint64_t human_sequence = 0;
    // The robot's next dispatch. While a human task blocks it (its reach leaves the robot's action no way,
    // and the plan orders the two), the person does theirs.
    const auto robot_dispatch = [&]() -> std::optional<v1::ConnectWorkerResponse> {
      for (int attempt = 0; attempt < 8; ++attempt) {
        if (auto next = robot.NextDispatch(std::chrono::seconds(1))) return next;
        const auto task = human.NextDispatch(std::chrono::seconds(1));
        if (!task || task->stop()) continue;
        const double start = std::max(done_at, task->start_window().lower_s());
        const double end = std::max(start, task->end_window().lower_s());
        human.Send(v1::TASK_EVENT_KIND_STARTED, task->task_id(), start, {}, ++human_sequence);
        EXPECT_EQ(human.AnswerTo(human_sequence)->acknowledged_sequence(), human_sequence);
        human.Send(v1::TASK_EVENT_KIND_FINISHED, task->task_id(), end,
                   task->object_choices().empty() ? std::string() : task->object_choices(0), ++human_sequence);
        EXPECT_EQ(human.AnswerTo(human_sequence)->acknowledged_sequence(), human_sequence);
        done.insert(task->task_id());
        done_at = end;
      }
      return std::nullopt;
    };
    auto dispatch = robot_dispatch();
    ASSERT_TRUE(dispatch.has_value());
    ASSERT_FALSE(dispatch->stop());
    const double start = std::max(done_at, dispatch->start_window().lower_s());
    done_at = std::max(start, dispatch->end_window().lower_s());
    robot.Send(v1::TASK_EVENT_KIND_STARTED, dispatch->task_id(), start, {}, 1);
    ASSERT_EQ(robot.AnswerTo(1)->acknowledged_sequence(), 1u);
    robot.Send(v1::TASK_EVENT_KIND_FINISHED, dispatch->task_id(), done_at, {}, 2);
    auto answer = robot.AnswerTo(2);
    ASSERT_TRUE(answer.has_value());
    ASSERT_EQ(answer->acknowledged_sequence(), 2u) << answer->rejected().message();
    done.insert(dispatch->task_id());
    // The robot starts its next task: its cube is GRASPED in the scene before the start is acknowledged.
    auto next = robot_dispatch();
    ASSERT_TRUE(next.has_value());
    ASSERT_FALSE(next->stop());
    ASSERT_FALSE(next->object_id().empty());
    held_cube = next->object_id();
    robot.Send(v1::TASK_EVENT_KIND_STARTED, next->task_id(), std::max(done_at, next->start_window().lower_s()), {}, 3);
    ASSERT_EQ(robot.AnswerTo(3)->acknowledged_sequence(), 3u);
    server->Kill();  // no shutdown: what was acknowledged is all that is stored
  }

  auto restarted = Start();
  ASSERT_NE(restarted, nullptr);
  auto executions = v1::ExecutionService::NewStub(restarted->channel());
  v1::GetExecutionRequest get;
  get.set_execution_id(id);
  v1::GetExecutionResponse interrupted;
  ASSERT_TRUE(executions->GetExecution(CallContext(kCallS).get(), get, &interrupted).ok());
  ASSERT_EQ(interrupted.execution().state(), v1::EXECUTION_STATE_INTERRUPTED);
  const int stored_events = interrupted.execution().history_size();

  v1::ResumeExecutionRequest resume;
  resume.set_execution_id("exec-404");
  v1::ResumeExecutionResponse resumed;
  EXPECT_EQ(executions->ResumeExecution(CallContext(kCallS).get(), resume, &resumed).error_code(), grpc::StatusCode::NOT_FOUND);
  // The cube the robot held when the server stopped: nobody knows where it is, so the resume waits for a
  // person to record it.
  auto scenes = v1::SceneService::NewStub(restarted->channel());
  const v1::Scene before_resume = StoredScene(*restarted);
  const auto held = std::find_if(before_resume.objects().begin(), before_resume.objects().end(),
                                 [&](const v1::Object& object) { return object.id() == held_cube; });
  ASSERT_NE(held, before_resume.objects().end());
  EXPECT_EQ(held->state(), v1::OBJECT_STATE_GRASPED);
  resume.set_execution_id(id);
  grpc::Status refused = executions->ResumeExecution(CallContext(kCallS).get(), resume, &resumed);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(refused.error_message(), HasSubstr(held_cube + "\" is GRASPED"));
  v1::UpdateObjectRequest put_down;
  put_down.mutable_object()->set_id(held_cube);
  put_down.mutable_object()->set_state(v1::OBJECT_STATE_FREE);
  put_down.mutable_update_mask()->add_paths("state");
  v1::UpdateObjectResponse updated;
  ASSERT_TRUE(scenes->UpdateObject(CallContext(kCallS).get(), put_down, &updated).ok());

  const grpc::Status status = executions->ResumeExecution(CallContext(kCallS).get(), resume, &resumed);
  ASSERT_TRUE(status.ok()) << status.error_message() << restarted->Log();
  const v1::Execution& running = resumed.execution();
  EXPECT_EQ(running.id(), id);
  EXPECT_EQ(running.state(), v1::EXECUTION_STATE_RUNNING);
  EXPECT_GE(running.now_s(), done_at - 1e-9) << "its time goes on from where it stopped";
  ASSERT_GT(running.history_size(), stored_events);
  EXPECT_EQ(running.history(stored_events).kind(), v1::EXECUTION_EVENT_KIND_RESUMED);
  EXPECT_EQ(running.tasks_size(), 4 - static_cast<int>(done.size())) << "a done task is not planned again";
  for (const v1::TaskProgress& task : running.tasks()) EXPECT_EQ(done.count(task.task_id()), 0u) << task.task_id();
  EXPECT_EQ(executions->ResumeExecution(CallContext(kCallS).get(), resume, &resumed).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);

  const auto cell = testing::Run(TANDEM_CELL_BIN, {"--server", restarted->address(), "--execution", id});
  EXPECT_EQ(cell.exit_code, 0) << cell.err << cell.out;
  v1::GetExecutionResponse ended;
  ASSERT_TRUE(executions->GetExecution(CallContext(kCallS).get(), get, &ended).ok());
  EXPECT_EQ(ended.execution().state(), v1::EXECUTION_STATE_SUCCEEDED) << ended.execution().failure();
  // Its whole history, before and after the stop, is one sequence.
  EXPECT_GT(ended.execution().history_size(), running.history_size());
  for (int i = 0; i < stored_events; ++i) {
    EXPECT_EQ(ended.execution().history(i).kind(), interrupted.execution().history(i).kind()) << i;
  }
  const v1::Scene scene = StoredScene(*restarted);
  std::set<std::string> fillers;
  for (const v1::Slot& slot : scene.slots()) {
    EXPECT_FALSE(slot.filled_by().empty()) << slot.label();
    fillers.insert(slot.filled_by());
  }
  EXPECT_EQ(fillers.size(), static_cast<size_t>(scene.slots_size())) << "a cube in two slots";
  EXPECT_EQ(restarted->Stop(), 0);
}

TEST_F(RestartTest, ABackupIsRefusedToAViewerAndLeavesNoFile) {
  const std::filesystem::path tokens = directory_.path() / "tokens";
  // "viewer-token" and "admin-token" by their SHA-256.
  std::ofstream(tokens) << "sha256:" << server::Sha256Hex("viewer-token") << " viewer\n"
                        << "sha256:" << server::Sha256Hex("admin-token") << " admin\n";
  auto server = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log",
                                     {"--tokens", tokens.string()});
  ASSERT_NE(server, nullptr);
  const std::filesystem::path backup = directory_.path() / "backup.db";
  const CommandResult refused =
      RunCli({"--server", server->address(), "--token", "viewer-token", "admin", "backup", backup.string()});
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_THAT(refused.err, ::testing::HasSubstr("PERMISSION_DENIED"));
  EXPECT_FALSE(std::filesystem::exists(backup));
  EXPECT_FALSE(std::filesystem::exists(backup.string() + ".partial"));
  const CommandResult taken =
      RunCli({"--server", server->address(), "--token", "admin-token", "admin", "backup", backup.string()});
  EXPECT_EQ(taken.exit_code, 0) << taken.err;
  EXPECT_TRUE(std::filesystem::exists(backup));
  EXPECT_EQ(server->Stop(), 0);
}

TEST_F(RestartTest, CommittedImportSurvivesKillDashNine) {
  auto server = Start();
  ASSERT_NE(server, nullptr);
  ASSERT_EQ(ImportFile(*server, "scenes/mosaic-16.json"), 16);
  server->Kill();  // no shutdown, no checkpoint: only the committed WAL remains

  auto restarted = Start();
  ASSERT_NE(restarted, nullptr);
  const v1::Scene scene = StoredScene(*restarted);
  EXPECT_EQ(scene.name(), "mosaic-16");
  EXPECT_EQ(scene.objects_size(), 16);
}

// In-flight streams end at once: the watch stream is ended by the server before the process exits, and
// nothing holds the shutdown to its grace (gRPC would wait the whole grace for a stream left open). The
// grace is long, so that only a held shutdown reaches it, however loaded the machine.
TEST_F(RestartTest, SigtermEndsOpenWatchStreamsAndExitsWithinTheGrace) {
  constexpr double kGraceS = 30.0;
  auto server = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log",
                                     {"--shutdown-grace", std::to_string(kGraceS)});
  ASSERT_NE(server, nullptr);
  auto stub = v1::SceneService::NewStub(server->channel());
  grpc::ClientContext watch_context;
  auto reader = stub->WatchScene(&watch_context, {});
  reader->WaitForInitialMetadata();
  // A watcher reads all the time, as a real one does.
  grpc::Status watch_status;
  std::thread watcher([&] {
    v1::WatchSceneResponse change;
    while (reader->Read(&change)) {
    }
    watch_status = reader->Finish();
  });

  const auto start = std::chrono::steady_clock::now();
  int exit_code = -1;
  std::thread stopper([&] { exit_code = server->Stop(); });
  watcher.join();
  stopper.join();
  const double exited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(exit_code, 0);
  // The server's own ending, not a connection dropped with the process.
  EXPECT_THAT(watch_status.error_message(), HasSubstr("server is shutting down")) << server->Log();
  EXPECT_LT(exited_s, kGraceS) << "the shutdown was held to its grace; log:\n" << server->Log();
  EXPECT_EQ(watch_status.error_code(), grpc::StatusCode::UNAVAILABLE);
}

TEST_F(RestartTest, UnopenableDatabaseFailsAtStartWithAClearMessage) {
  const auto not_a_database = directory_.path() / "garbage.db";
  {
    std::ofstream out(not_a_database);
    out << std::string(4096, 'x');
  }
  const auto result = testing::Run(TANDEM_SERVER_BIN, {"--listen", "127.0.0.1:0", "--db", not_a_database.string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.out + result.err, ::testing::HasSubstr(not_a_database.string()));
}

}  // namespace
}  // namespace tandem::testing
