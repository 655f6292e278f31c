// ExecutionService over real gRPC: a mosaic-9 execution on the virtual clock with scripted robot and human
// workers on their own streams fills every slot with a cube of the required colour, plans every robot
// action online, and ends with metrics that add up; one execution at a time; cancel stops the workers; bad
// streams and reports get a clear status.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

using ::testing::HasSubstr;
using WorkerStream = grpc::ClientReaderWriter<v1::ConnectWorkerRequest, v1::ConnectWorkerResponse>;

std::unique_ptr<grpc::ClientContext> Context(double seconds = 30) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(int64_t(seconds * 1000)));
  return context;
}

// One worker's stream, with a thread that queues what the server sends down.
class Worker {
 public:
  Worker(v1::ExecutionService::Stub& stub, const std::string& execution, const std::string& id)
      : id_(id), execution_(execution), context_(Context(120)), stream_(stub.ConnectWorker(context_.get())) {
    Send(v1::TASK_EVENT_KIND_UNSPECIFIED, "", 0.0);
    reader_ = std::thread([this] {
      v1::ConnectWorkerResponse response;
      while (stream_->Read(&response)) {
        std::lock_guard lock(mutex_);
        received_.push_back(response);
        ready_.notify_all();
      }
    });
  }
  ~Worker() { Close(); }

  void Send(v1::TaskEventKind event, const std::string& task, double time_s, const std::string& object_id = {}) {
    v1::ConnectWorkerRequest request;
    request.set_execution_id(execution_);
    request.set_worker_id(id_);
    request.set_task_id(task);
    request.set_event(event);
    request.set_time_s(time_s);
    request.set_object_id(object_id);
    ASSERT_TRUE(stream_->Write(request)) << id_;
  }

  // The next message down, waiting up to 20 s.
  std::optional<v1::ConnectWorkerResponse> Next() {
    std::unique_lock lock(mutex_);
    if (!ready_.wait_for(lock, std::chrono::seconds(20), [&] { return !received_.empty(); })) return std::nullopt;
    v1::ConnectWorkerResponse response = received_.front();
    received_.pop_front();
    return response;
  }

  grpc::Status Close() {
    if (closed_) return status_;
    closed_ = true;
    stream_->WritesDone();
    if (reader_.joinable()) reader_.join();
    status_ = stream_->Finish();
    return status_;
  }

 private:
  std::string id_;
  std::string execution_;
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<WorkerStream> stream_;
  std::thread reader_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<v1::ConnectWorkerResponse> received_;
  bool closed_ = false;
  grpc::Status status_;
};

class ExecutionServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log");
    ASSERT_NE(server_, nullptr);
    executions_ = v1::ExecutionService::NewStub(server_->channel());
    scenes_ = v1::SceneService::NewStub(server_->channel());
    v1::ImportSceneRequest request;
    request.set_scene_json(ReadDataFile("scenes/mosaic-9.json"));
    v1::ImportSceneResponse response;
    ASSERT_TRUE(scenes_->ImportScene(Context().get(), request, &response).ok());
  }

  v1::Execution StartMosaic(grpc::Status* status = nullptr) {
    v1::StartExecutionRequest request;
    request.mutable_mosaic();
    request.set_clock(v1::CLOCK_MODE_VIRTUAL);
    request.set_seed(1);
    v1::StartExecutionResponse response;
    const grpc::Status started = executions_->StartExecution(Context().get(), request, &response);
    if (status) *status = started;
    else EXPECT_TRUE(started.ok()) << started.error_message();
    return response.execution();
  }

  v1::Execution Get(const std::string& id) {
    v1::GetExecutionRequest request;
    request.set_execution_id(id);
    v1::GetExecutionResponse response;
    EXPECT_TRUE(executions_->GetExecution(Context().get(), request, &response).ok());
    return response.execution();
  }

  const v1::TaskProgress* Task(const v1::Execution& execution, const std::string& id) {
    for (const auto& task : execution.tasks()) {
      if (task.task_id() == id) return &task;
    }
    return nullptr;
  }

  // Polls until `task` has `status` (the server handles a stream's reports in order, asynchronously).
  v1::Execution WaitFor(const std::string& execution, const std::string& task, v1::TaskStatus status) {
    for (int i = 0; i < 2000; ++i) {
      v1::Execution now = Get(execution);
      const v1::TaskProgress* progress = Task(now, task);
      if ((progress && progress->status() == status) || now.state() != v1::EXECUTION_STATE_RUNNING) return now;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ADD_FAILURE() << task << " never reached status " << v1::TaskStatus_Name(status);
    return Get(execution);
  }

  TemporaryDirectory directory_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<v1::ExecutionService::Stub> executions_;
  std::unique_ptr<v1::SceneService::Stub> scenes_;
};

// The nominal duration of `task` on `worker` in the plan's expected schedule.
double ExpectedDuration(const v1::Execution& execution, const std::string& worker, const std::string& task) {
  for (const auto& timeline : execution.plan().timelines()) {
    if (timeline.worker_id() != worker) continue;
    for (const auto& token : timeline.tokens()) {
      if (token.value() == task) return token.expected_end_s() - token.expected_start_s();
    }
  }
  ADD_FAILURE() << task << " is not on " << worker << "'s timeline";
  return 1.0;
}

TEST_F(ExecutionServiceTest, AMosaicIsExecutedByScriptedWorkersAndTheSceneFollows) {
  const v1::Execution started = StartMosaic();
  ASSERT_EQ(started.state(), v1::EXECUTION_STATE_RUNNING);
  ASSERT_EQ(started.tasks_size(), 9);
  std::map<std::string, std::unique_ptr<Worker>> workers;
  workers["robot"] = std::make_unique<Worker>(*executions_, started.id(), "robot");
  workers["human"] = std::make_unique<Worker>(*executions_, started.id(), "human");

  // A discrete-event run: each worker starts what it is sent at once and finishes after the plan's
  // expected duration; time moves to the next end.
  double now = 0.0;
  std::multimap<double, std::pair<std::string, v1::ConnectWorkerResponse>> ends;  // time -> (worker, task)
  std::map<std::string, int> received;  // dispatches taken per worker
  int robot_actions = 0;
  for (int step = 0; step < 100; ++step) {
    v1::Execution current = Get(started.id());
    if (current.state() != v1::EXECUTION_STATE_RUNNING) break;
    for (const auto& task : current.tasks()) {
      if (task.status() != v1::TASK_STATUS_DISPATCHED) continue;
      auto dispatch = workers.at(task.worker_id())->Next();
      ASSERT_TRUE(dispatch.has_value()) << "no dispatch of " << task.task_id() << " reached " << task.worker_id();
      ASSERT_EQ(dispatch->task_id(), task.task_id());
      if (task.worker_id() == "robot") {
        EXPECT_FALSE(dispatch->object_id().empty());
        EXPECT_GE(dispatch->movements_size(), 8) << "a pick-and-place's movements";
        ++robot_actions;
      }
      workers.at(task.worker_id())->Send(v1::TASK_EVENT_KIND_STARTED, task.task_id(), now);
      WaitFor(started.id(), task.task_id(), v1::TASK_STATUS_RUNNING);
      ends.insert({now + ExpectedDuration(current, task.worker_id(), task.task_id()), {task.worker_id(), *dispatch}});
    }
    if (ends.empty()) {
      // Nothing under way: let time pass for a window to open.
      now += 0.5;
      workers.at("robot")->Send(v1::TASK_EVENT_KIND_UNSPECIFIED, "", now);
      continue;
    }
    const auto next = ends.begin();
    now = next->first;
    const auto [worker, dispatch] = next->second;
    ends.erase(next);
    workers.at(worker)->Send(v1::TASK_EVENT_KIND_FINISHED, dispatch.task_id(), now,
                             worker == "robot" ? dispatch.object_id() : "");
    WaitFor(started.id(), dispatch.task_id(), v1::TASK_STATUS_DONE);
  }

  const v1::Execution done = Get(started.id());
  ASSERT_EQ(done.state(), v1::EXECUTION_STATE_SUCCEEDED) << done.failure();
  EXPECT_GT(robot_actions, 0);
  for (const auto& task : done.tasks()) EXPECT_EQ(task.status(), v1::TASK_STATUS_DONE) << task.task_id();
  // Inside their bounds, the durations were absorbed by the plan.
  const v1::ExecutionMetrics& metrics = done.metrics();
  EXPECT_EQ(metrics.replans(), 0);
  EXPECT_DOUBLE_EQ(metrics.process_time_s(), std::max(metrics.robot_time_s(), metrics.human_time_s()));
  EXPECT_NEAR(metrics.idle_time_percent(),
              100.0 * std::abs(metrics.robot_time_s() - metrics.human_time_s()) / metrics.process_time_s(), 1e-9);
  EXPECT_NEAR(metrics.process_time_s(), started.plan().objectives().makespan_s(), 1e-3);
  EXPECT_GT(metrics.robot_distance_rad(), 0.0);
  // Every worker is told to stop.
  for (auto& [id, worker] : workers) {
    auto stop = worker->Next();
    ASSERT_TRUE(stop.has_value()) << id;
    EXPECT_TRUE(stop->stop()) << id;
    EXPECT_TRUE(worker->Close().ok()) << id;
  }

  // The scene followed the work: each slot holds a placed cube of the colour it requires.
  v1::GetSceneResponse scene;
  ASSERT_TRUE(scenes_->GetScene(Context().get(), {}, &scene).ok());
  std::map<std::string, const v1::Object*> in_slot;
  for (const auto& object : scene.scene().objects()) {
    if (object.state() == v1::OBJECT_STATE_PLACED) in_slot[object.slot_label()] = &object;
  }
  ASSERT_EQ(scene.scene().slots_size(), 9);
  for (const auto& slot : scene.scene().slots()) {
    ASSERT_TRUE(in_slot.count(slot.label())) << slot.label() << " is empty";
    // The execution names the cube it recorded there.
    const v1::TaskProgress* task = Task(done, "PickPlace_" + slot.label());
    ASSERT_NE(task, nullptr);
    EXPECT_EQ(task->object_id(), in_slot.at(slot.label())->id()) << slot.label();
    for (const auto& [key, value] : slot.required_tags()) {
      EXPECT_EQ(in_slot.at(slot.label())->tags().at(key), value) << slot.label();
    }
  }
}

TEST_F(ExecutionServiceTest, OneExecutionAtATimeAndCancelStopsTheWorkers) {
  const v1::Execution first = StartMosaic();
  grpc::Status second_status;
  StartMosaic(&second_status);
  EXPECT_EQ(second_status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(second_status.error_message(), HasSubstr(first.id()));

  Worker robot(*executions_, first.id(), "robot");
  v1::CancelExecutionRequest cancel;
  cancel.set_execution_id(first.id());
  v1::CancelExecutionResponse cancelled;
  ASSERT_TRUE(executions_->CancelExecution(Context().get(), cancel, &cancelled).ok());
  EXPECT_EQ(cancelled.execution().state(), v1::EXECUTION_STATE_CANCELLED);
  // The robot had a dispatch or not; the last message it gets is the stop.
  std::optional<v1::ConnectWorkerResponse> message;
  do {
    message = robot.Next();
  } while (message && !message->stop());
  ASSERT_TRUE(message.has_value());
  EXPECT_THAT(message->stop_reason(), HasSubstr("CANCELLED"));
  EXPECT_TRUE(robot.Close().ok());
  // The cell is free again, and the list shows both, newest first.
  const v1::Execution third = StartMosaic();
  v1::ListExecutionsResponse listed;
  ASSERT_TRUE(executions_->ListExecutions(Context().get(), {}, &listed).ok());
  ASSERT_EQ(listed.executions_size(), 2);
  EXPECT_EQ(listed.executions(0).id(), third.id());
  EXPECT_EQ(listed.executions(1).id(), first.id());
}

TEST_F(ExecutionServiceTest, BadStreamsAndReportsGetAClearStatus) {
  {
    v1::GetExecutionRequest request;
    request.set_execution_id("exec-9");
    v1::GetExecutionResponse response;
    const grpc::Status status = executions_->GetExecution(Context().get(), request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_THAT(status.error_message(), HasSubstr("\"exec-9\" not found"));
  }
  const v1::Execution execution = StartMosaic();
  {
    Worker unknown(*executions_, "exec-42", "robot");
    const grpc::Status status = unknown.Close();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_THAT(status.error_message(), HasSubstr("exec-42"));
  }
  {
    Worker welder(*executions_, execution.id(), "welder");
    const grpc::Status status = welder.Close();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(status.error_message(), HasSubstr("\"welder\" is not a worker"));
  }
  Worker robot(*executions_, execution.id(), "robot");
  auto dispatch = robot.Next();
  ASSERT_TRUE(dispatch.has_value());
  {
    Worker twin(*executions_, execution.id(), "robot");
    const grpc::Status status = twin.Close();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
    EXPECT_THAT(status.error_message(), HasSubstr("already connected"));
  }
  const size_t history = Get(execution.id()).history_size();
  robot.Send(v1::TASK_EVENT_KIND_FINISHED, dispatch->task_id(), 0.0);
  const grpc::Status status = robot.Close();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(status.error_message(), HasSubstr("not started yet"));
  EXPECT_EQ(Get(execution.id()).history_size(), history) << "a refused report changes nothing";
  EXPECT_EQ(Get(execution.id()).state(), v1::EXECUTION_STATE_RUNNING);
}

}  // namespace
}  // namespace tandem::testing
