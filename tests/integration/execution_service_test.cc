// ExecutionService over real gRPC: a mosaic-9 execution on the virtual clock with scripted robot and human
// workers on their own streams fills every slot with a cube of the required colour, plans every robot
// action online, and ends with metrics that add up; one execution at a time; cancel stops the workers; bad
// streams and reports get a clear status.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <SQLiteCpp/SQLiteCpp.h>

#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/robot.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "core/common/str_cat.h"
#include "tests/integration/server_process.h"
#include "tests/integration/worker_stream.h"

namespace tandem::testing {
namespace {

using ::testing::ContainsRegex;
using ::testing::HasSubstr;
using ::testing::Not;

// Calls of this suite get 30 s unless they say otherwise.
constexpr double kCallS = 30;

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

class ExecutionServiceTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerTest::SetUp();
    if (HasFatalFailure()) return;
    executions_ = v1::ExecutionService::NewStub(server_->channel());
    scenes_ = v1::SceneService::NewStub(server_->channel());
    ASSERT_TRUE(ImportDataScene(server_->channel(), "scenes/mosaic-9.json").ok());
  }

  // The server again on the same database, with `flags`; the stubs on its new channel. (Ours are dropped
  // first: an open channel would hold the graceful stop to its grace period.)
  void RestartWith(const std::vector<std::string>& flags) {
    executions_.reset();
    scenes_.reset();
    server_->Stop();
    server_ = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log", flags);
    ASSERT_NE(server_, nullptr);
    executions_ = v1::ExecutionService::NewStub(server_->channel());
    scenes_ = v1::SceneService::NewStub(server_->channel());
  }

  v1::Execution StartMosaic(grpc::Status* status = nullptr) {
    v1::StartExecutionResponse response;
    const grpc::Status started = StartMosaicExecution(server_->channel(), 1, v1::CLOCK_MODE_VIRTUAL, &response);
    if (status) *status = started;
    else EXPECT_TRUE(started.ok()) << started.error_message();
    return response.execution();
  }

  // mosaic-9's robot tasks (its orange and blue slots) for the robot alone: no human task beside its
  // actions, so that no action waits for one to end while a test holds the clock still.
  v1::Execution StartRobotAlone() {
    v1::GetSceneResponse scene;
    EXPECT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &scene).ok());
    v1::StartExecutionRequest request;
    v1::ProcessModel& model = *request.mutable_model();
    model.set_name("mosaic-9, the robot alone");
    v1::Worker& robot = *model.add_workers();
    robot.set_id("robot");
    robot.set_kind(v1::WORKER_KIND_ROBOT);
    v1::Target& mosaic = *model.add_targets();
    mosaic.set_id("mosaic");
    for (const v1::Slot& slot : scene.scene().slots()) {
      if (slot.required_tags().at("color") == "white") continue;  // the human's alone
      v1::Task& task = *model.add_tasks();
      task.set_id("PickPlace_" + slot.label());
      v1::TaskDuration& duration = *task.add_durations();
      duration.set_worker_id("robot");
      duration.set_nominal_s(6.0);
      duration.set_delta_s(3.0);
      mosaic.add_task_ids(task.id());
    }
    v1::PlanProcessRequest plan_request;
    *plan_request.mutable_model() = model;
    plan_request.set_seed(1);
    v1::PlanProcessResponse planned;
    const grpc::Status plan_status = v1::PlannerService::NewStub(server_->channel())
                                         ->PlanProcess(CallContext(kCallS).get(), plan_request, &planned);
    EXPECT_TRUE(plan_status.ok()) << plan_status.error_message();
    *request.mutable_plan() = planned.plan();
    request.set_clock(v1::CLOCK_MODE_VIRTUAL);
    request.set_seed(1);
    v1::StartExecutionResponse response;
    const grpc::Status started = executions_->StartExecution(CallContext(kCallS).get(), request, &response);
    EXPECT_TRUE(started.ok()) << started.error_message();
    return response.execution();
  }

  // The cube the stored scene has in slot `label`, empty if none.
  std::string SlotFiller(const std::string& label) {
    v1::GetSlotRequest request;
    request.set_label(label);
    v1::GetSlotResponse response;
    EXPECT_TRUE(scenes_->GetSlot(CallContext(kCallS).get(), request, &response).ok()) << label;
    return response.slot().filled_by();
  }

  v1::Execution Get(const std::string& id) {
    v1::GetExecutionRequest request;
    request.set_execution_id(id);
    v1::GetExecutionResponse response;
    EXPECT_TRUE(executions_->GetExecution(CallContext(kCallS).get(), request, &response).ok());
    return response.execution();
  }

  const v1::TaskProgress* Task(const v1::Execution& execution, const std::string& id) {
    for (const auto& task : execution.tasks()) {
      if (task.task_id() == id) return &task;
    }
    return nullptr;
  }

  // Polls until `task` has `status`, or is on `worker` (the server handles a stream's reports in order,
  // asynchronously).
  v1::Execution WaitFor(const std::string& execution, const std::string& task, v1::TaskStatus status,
                        const std::string& worker = {}) {
    for (int i = 0; i < 2000; ++i) {
      v1::Execution now = Get(execution);
      const v1::TaskProgress* progress = Task(now, task);
      // With `worker`: until the task has moved to that worker, whatever its status.
      const bool reached = progress && (worker.empty() ? progress->status() == status : progress->worker_id() == worker);
      if (reached || now.state() != v1::EXECUTION_STATE_RUNNING) return now;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ADD_FAILURE() << task << " never reached status " << v1::TaskStatus_Name(status);
    return Get(execution);
  }

  // The execution's events, a line each, for a failure's message.
  static std::string HistoryText(const v1::Execution& execution) {
    std::string text;
    for (const v1::ExecutionEvent& e : execution.history()) {
      text += StrCat("\n  ", e.time_s(), " ", v1::ExecutionEventKind_Name(e.kind()), " ", e.task_id(), " ", e.detail());
    }
    return text;
  }

  static int Count(const v1::Execution& execution, v1::ExecutionEventKind kind) {
    return static_cast<int>(std::count_if(execution.history().begin(), execution.history().end(),
                                          [&](const v1::ExecutionEvent& e) { return e.kind() == kind; }));
  }

  // Polls until the history holds `count` events of `kind`, or the execution ended.
  void WaitForEvents(const std::string& execution, v1::ExecutionEventKind kind, int count) {
    for (int i = 0; i < 2000; ++i) {
      const v1::Execution now = Get(execution);
      if (Count(now, kind) >= count || now.state() != v1::EXECUTION_STATE_RUNNING) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ADD_FAILURE() << "never " << count << " events " << v1::ExecutionEventKind_Name(kind);
  }

  // A discrete-event run of scripted workers on their own streams: each starts what it is sent at once
  // (or refuses it, if listed) and finishes after `duration` (the plan's expected one by default); time
  // moves to the next end. `on_dispatch` sees every dispatch first.
  struct Script {
    std::function<double(const std::string& worker, const std::string& task, double expected)> duration =
        [](const std::string&, const std::string&, double expected) { return expected; };
    std::multiset<std::string> refusing;  // human tasks the human refuses, once per entry
    std::function<void(const std::string& worker, const v1::ConnectWorkerResponse&)> on_dispatch;
    std::function<void(const std::string& task)> on_done;
    std::map<std::string, std::unique_ptr<Worker>> workers;
    int robot_actions = 0;
    // The last FINISHED sent: by whom, with which sequence (each FINISHED asks for an acknowledgement).
    std::string last_reporter;
    std::uint64_t last_sequence = 0;
  };

  void Drive(const v1::Execution& started, Script& script) {
    for (const char* id : {"robot", "human"}) script.workers[id] = std::make_unique<Worker>(*executions_, started.id(), id);
    double now = 0.0;
    std::multimap<double, std::pair<std::string, v1::ConnectWorkerResponse>> ends;  // time -> (worker, dispatch)
    for (int step = 0; step < 200; ++step) {
      v1::Execution current = Get(started.id());
      if (current.state() != v1::EXECUTION_STATE_RUNNING) return;
      for (const auto& task : current.tasks()) {
        if (task.status() != v1::TASK_STATUS_DISPATCHED) continue;
        Worker& worker = *script.workers.at(task.worker_id());
        std::optional<v1::ConnectWorkerResponse> dispatch;
        do {
          dispatch = worker.Next();  // a replan may have re-sent windows of an earlier dispatch
        } while (dispatch && dispatch->task_id() != task.task_id() && !dispatch->stop());
        ASSERT_TRUE(dispatch.has_value()) << "no dispatch of " << task.task_id() << " reached " << task.worker_id();
        ASSERT_EQ(dispatch->task_id(), task.task_id());
        if (script.on_dispatch) script.on_dispatch(task.worker_id(), *dispatch);
        if (task.worker_id() == "human") {
          EXPECT_GT(dispatch->object_choices_size(), 0) << task.task_id();
        }
        if (task.worker_id() == "robot") {
          EXPECT_FALSE(dispatch->object_id().empty());
          EXPECT_GE(dispatch->movements_size(), 8) << "a pick-and-place's movements";
          ++script.robot_actions;
        }
        if (const auto refusal = script.refusing.find(task.task_id());
            task.worker_id() == "human" && refusal != script.refusing.end()) {
          script.refusing.erase(refusal);
          const int before = Count(current, v1::EXECUTION_EVENT_KIND_REFUSED);
          worker.Send(v1::TASK_EVENT_KIND_REFUSED, task.task_id(), now);
          WaitForEvents(started.id(), v1::EXECUTION_EVENT_KIND_REFUSED, before + 1);
          continue;
        }
        worker.Send(v1::TASK_EVENT_KIND_STARTED, task.task_id(), now);
        WaitFor(started.id(), task.task_id(), v1::TASK_STATUS_RUNNING);
        const double expected = ExpectedDuration(current, task.worker_id(), task.task_id());
        ends.insert({now + script.duration(task.worker_id(), task.task_id(), expected), {task.worker_id(), *dispatch}});
      }
      if (ends.empty()) {
        now += 0.5;  // nothing under way: let time pass for a window to open
        script.workers.at("robot")->Send(v1::TASK_EVENT_KIND_UNSPECIFIED, "", now);
        continue;
      }
      const auto next = ends.begin();
      now = next->first;
      const auto [worker, dispatch] = next->second;
      ends.erase(next);
      script.last_reporter = worker;
      script.workers.at(worker)->Send(v1::TASK_EVENT_KIND_FINISHED, dispatch.task_id(), now,
                                      worker == "robot" ? dispatch.object_id() : "", ++script.last_sequence);
      WaitFor(started.id(), dispatch.task_id(), v1::TASK_STATUS_DONE);
      if (script.on_done) script.on_done(dispatch.task_id());
    }
    ADD_FAILURE() << "the execution did not end within 200 steps";
  }

  // The scene's slots each hold a placed cube of the colour they require.
  void ExpectEverySlotFilledRight() {
    v1::GetSceneResponse scene;
    ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &scene).ok());
    std::map<std::string, const v1::Object*> in_slot;
    for (const auto& object : scene.scene().objects()) {
      if (object.state() == v1::OBJECT_STATE_PLACED) in_slot[object.slot_label()] = &object;
    }
    for (const auto& slot : scene.scene().slots()) {
      ASSERT_TRUE(in_slot.count(slot.label())) << slot.label() << " is empty";
      for (const auto& [key, value] : slot.required_tags()) {
        EXPECT_EQ(in_slot.at(slot.label())->tags().at(key), value) << slot.label();
      }
    }
  }

  std::unique_ptr<v1::ExecutionService::Stub> executions_;
  std::unique_ptr<v1::SceneService::Stub> scenes_;
};

TEST_F(ExecutionServiceTest, AMosaicIsExecutedByScriptedWorkersAndTheSceneFollows) {
  const v1::Execution started = StartMosaic();
  ASSERT_EQ(started.state(), v1::EXECUTION_STATE_RUNNING);
  ASSERT_EQ(started.tasks_size(), 9);
  Script script;
  Drive(started, script);
  const int robot_actions = script.robot_actions;
  std::map<std::string, std::unique_ptr<Worker>>& workers = script.workers;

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
  // Every worker is told to stop; the report that ended the execution is acknowledged first.
  for (auto& [id, worker] : workers) {
    bool acknowledged = false;
    std::optional<v1::ConnectWorkerResponse> message;
    while ((message = worker->Next()) && !message->stop()) {
      if (message->acknowledged_sequence() == script.last_sequence) acknowledged = true;
    }
    ASSERT_TRUE(message.has_value()) << id;
    EXPECT_TRUE(message->stop()) << id;
    if (id == script.last_reporter) {
      EXPECT_TRUE(acknowledged) << "the final report got a stop, not its answer";
    }
    EXPECT_TRUE(worker->Close().ok()) << id;
  }

  // The scene followed the work: each slot holds a placed cube of the colour it requires, the one the
  // execution names.
  ExpectEverySlotFilledRight();
  v1::GetSceneResponse scene;
  ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &scene).ok());
  ASSERT_EQ(scene.scene().slots_size(), 9);
  for (const auto& object : scene.scene().objects()) {
    if (object.state() != v1::OBJECT_STATE_PLACED) continue;
    const v1::TaskProgress* task = Task(done, "PickPlace_" + object.slot_label());
    ASSERT_NE(task, nullptr);
    EXPECT_EQ(task->object_id(), object.id()) << object.slot_label();
  }
}

// On a fresh database the robot's bounds come from its actions planned beforehand (the duration estimate).
// A robot with nobody near it is never slowed: it takes exactly its dispatched trajectories' time, and
// that is inside every task's bound.
TEST_F(ExecutionServiceTest, ARobotThatPlaysItsDispatchedTrajectoriesExactlyOverrunsNoTask) {
  const v1::Execution started = StartMosaic();
  ASSERT_EQ(started.state(), v1::EXECUTION_STATE_RUNNING);
  Script script;
  std::map<std::string, double> played;  // robot task -> its last dispatched action's duration
  script.on_dispatch = [&](const std::string& worker, const v1::ConnectWorkerResponse& dispatch) {
    if (worker != "robot") return;
    double duration = 0.0;
    for (const v1::Movement& movement : dispatch.movements()) duration += movement.duration_s();
    played[dispatch.task_id()] = duration;
  };
  script.duration = [&](const std::string& worker, const std::string& task, double expected) {
    return worker == "robot" ? played.at(task) : expected;
  };
  Drive(started, script);
  const v1::Execution done = Get(started.id());
  ASSERT_EQ(done.state(), v1::EXECUTION_STATE_SUCCEEDED) << done.failure();
  EXPECT_EQ(done.metrics().tasks_outside_bounds(), 0);
  for (const v1::ExecutionEvent& event : done.history()) {
    EXPECT_NE(event.kind(), v1::EXECUTION_EVENT_KIND_OVERRUN) << event.task_id() << " on " << event.worker_id();
  }
  int robot_tasks = 0;
  for (const auto& timeline : done.initial_plan().timelines()) {
    if (timeline.worker_id() != "robot") continue;
    for (const v1::Token& token : timeline.tokens()) {
      ++robot_tasks;
      ASSERT_TRUE(played.count(token.value())) << token.value() << " was never dispatched";
      EXPECT_LE(played.at(token.value()), token.duration().upper_s()) << token.value();
    }
  }
  EXPECT_GT(robot_tasks, 0);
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
  ASSERT_TRUE(executions_->CancelExecution(CallContext(kCallS).get(), cancel, &cancelled).ok());
  EXPECT_EQ(cancelled.execution().state(), v1::EXECUTION_STATE_CANCELLED);
  // The robot had a dispatch or not; the last message it gets is the stop.
  const std::optional<v1::ConnectWorkerResponse> message = robot.NextStop();
  ASSERT_TRUE(message.has_value());
  EXPECT_THAT(message->stop_reason(), HasSubstr("CANCELLED"));
  EXPECT_TRUE(robot.Close().ok());
  // The cell is free again, and the list shows both, newest first.
  const v1::Execution third = StartMosaic();
  v1::ListExecutionsResponse listed;
  ASSERT_TRUE(executions_->ListExecutions(CallContext(kCallS).get(), {}, &listed).ok());
  ASSERT_EQ(listed.executions_size(), 2);
  EXPECT_EQ(listed.executions(0).id(), third.id());
  EXPECT_EQ(listed.executions(1).id(), first.id());
}

TEST_F(ExecutionServiceTest, BadStreamsAndReportsGetAClearStatus) {
  {
    v1::GetExecutionRequest request;
    request.set_execution_id("exec-9");
    v1::GetExecutionResponse response;
    const grpc::Status status = executions_->GetExecution(CallContext(kCallS).get(), request, &response);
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
  auto dispatch = robot.NextDispatch();
  ASSERT_TRUE(dispatch.has_value());
  // A refused report is answered with why, changes nothing, and leaves the stream open.
  const size_t history = Get(execution.id()).history_size();
  robot.Send(v1::TASK_EVENT_KIND_FINISHED, dispatch->task_id(), 0.0, {}, 7);
  auto refused = robot.AnswerTo(7);
  ASSERT_TRUE(refused.has_value());
  ASSERT_TRUE(refused->has_rejected());
  EXPECT_EQ(refused->rejected().code(), static_cast<int>(grpc::StatusCode::FAILED_PRECONDITION));
  EXPECT_THAT(refused->rejected().message(), HasSubstr("not started yet"));
  EXPECT_EQ(Get(execution.id()).history_size(), history) << "a refused report changes nothing";
  // A reason too long for a screen, and a time past any execution's, are refused naming the field, and the
  // virtual clock does not move.
  robot.Send(v1::TASK_EVENT_KIND_REFUSED, dispatch->task_id(), 0.0, {}, 8, std::string(2000, 'x'));
  auto too_long = robot.AnswerTo(8);
  ASSERT_TRUE(too_long.has_value());
  EXPECT_THAT(too_long->rejected().message(), HasSubstr("message: 2000 bytes"));
  robot.Send(v1::TASK_EVENT_KIND_STARTED, dispatch->task_id(), 1e308, {}, 9);
  auto far = robot.AnswerTo(9);
  ASSERT_TRUE(far.has_value());
  EXPECT_EQ(far->rejected().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_THAT(far->rejected().message(), HasSubstr("time_s: 1e+308"));
  // A report that fails only on the executive's checks does not move the clock either.
  robot.Send(v1::TASK_EVENT_KIND_FINISHED, dispatch->task_id(), 50.0, {}, 10);
  ASSERT_TRUE(robot.AnswerTo(10)->has_rejected());
  EXPECT_EQ(Get(execution.id()).now_s(), 0.0);
  // The stream still works.
  robot.Send(v1::TASK_EVENT_KIND_STARTED, dispatch->task_id(), 0.0, {}, 11);
  auto taken = robot.AnswerTo(11);
  ASSERT_TRUE(taken.has_value());
  EXPECT_EQ(taken->acknowledged_sequence(), 11u);
  EXPECT_EQ(Get(execution.id()).history_size(), history + 1);
  EXPECT_EQ(Get(execution.id()).state(), v1::EXECUTION_STATE_RUNNING);
  EXPECT_TRUE(robot.Close().ok());
}

TEST_F(ExecutionServiceTest, APlanWithANaNWindowIsRefusedAtStartNamingTheField) {
  v1::PlanProcessRequest plan_request;
  plan_request.mutable_mosaic();
  plan_request.set_return_model(true);
  v1::PlanProcessResponse planned;
  auto planner = v1::PlannerService::NewStub(server_->channel());
  ASSERT_TRUE(planner->PlanProcess(CallContext(kCallS).get(), plan_request, &planned).ok());
  v1::StartExecutionRequest request;
  *request.mutable_model() = planned.model();
  *request.mutable_plan() = planned.plan();
  request.set_clock(v1::CLOCK_MODE_VIRTUAL);
  request.mutable_plan()->mutable_timelines(0)->mutable_tokens(0)->mutable_start()->set_upper_s(std::nan(""));
  v1::StartExecutionResponse response;
  const grpc::Status status = executions_->StartExecution(CallContext(kCallS).get(), request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("plan.timelines[0].tokens[0].start.upper_s: nan"));
  v1::ListExecutionsResponse listed;
  ASSERT_TRUE(executions_->ListExecutions(CallContext(kCallS).get(), {}, &listed).ok());
  EXPECT_EQ(listed.executions_size(), 0) << "nothing stored";
}

TEST_F(ExecutionServiceTest, TheMovementLevelBaselineReplaysItsOfflineActionsAndFillsTheMosaic) {
  v1::StartExecutionRequest request;
  request.mutable_mosaic()->set_level(v1::MOSAIC_LEVEL_MOVEMENT);
  request.set_clock(v1::CLOCK_MODE_VIRTUAL);
  v1::StartExecutionResponse response;
  // Its actions are its own: an action strategy is refused, as are the task-level baseline and history.
  for (auto spoil : std::vector<std::function<void(v1::StartExecutionRequest&)>>{
           [](v1::StartExecutionRequest& r) { r.set_action_strategy(v1::ACTION_STRATEGY_MULTI_GOAL); },
           [](v1::StartExecutionRequest& r) { r.set_process_strategy(v1::PROCESS_STRATEGY_FIXED_DURATION); },
           [](v1::StartExecutionRequest& r) { r.mutable_mosaic()->set_durations_from_history(true); },
           [](v1::StartExecutionRequest& r) { r.mutable_mosaic()->set_level(static_cast<v1::MosaicLevel>(7)); }}) {
    v1::StartExecutionRequest spoilt = request;
    spoil(spoilt);
    const grpc::Status status = executions_->StartExecution(CallContext(60).get(), spoilt, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
    EXPECT_THAT(status.error_message(), ::testing::AnyOf(HasSubstr("action_strategy:"), HasSubstr("process_strategy:"),
                                                         HasSubstr("mosaic.durations_from_history:"),
                                                         HasSubstr("mosaic.level: unknown enum value 7")));
  }
  const grpc::Status started = executions_->StartExecution(CallContext(60).get(), request, &response);
  ASSERT_TRUE(started.ok()) << started.error_message();
  std::map<std::string, std::string> robot_cubes;  // task -> the cube its first dispatch picks
  int replayed = 0;  // robot dispatches whose every path is the offline one
  Script script;
  script.on_dispatch = [&](const std::string& worker, const v1::ConnectWorkerResponse& dispatch) {
    if (worker != "robot") return;
    robot_cubes.insert({dispatch.task_id(), dispatch.object_id()});
    replayed += std::all_of(dispatch.movements().begin(), dispatch.movements().end(), [](const v1::Movement& m) {
      return m.path_source() == v1::PATH_SOURCE_CACHE_HIT;
    });
  };
  Drive(response.execution(), script);
  const v1::Execution done = Get(response.execution().id());
  ASSERT_EQ(done.state(), v1::EXECUTION_STATE_SUCCEEDED) << done.failure();
  ExpectEverySlotFilledRight();
  EXPECT_GT(script.robot_actions, 0);
  EXPECT_GT(replayed, 0) << "the first robot action, from where the offline phase started, is replayed";
  for (const auto& task : done.tasks()) {
    if (task.worker_id() != "robot") continue;
    EXPECT_EQ(task.object_id(), robot_cubes.at(task.task_id())) << task.task_id() << " placed the cube it was dispatched with";
  }
}

TEST_F(ExecutionServiceTest, PlanningLatencyIsChargedOnAVirtualClockOnlyWithinItsBoundsAndDelaysTheRobotsStart) {
  struct Case {
    v1::ClockMode clock;
    v1::PlanningLatency::Charge charge;
    double replan_s, action_s;
    std::string names;
  };
  const std::vector<Case> refused = {
      {v1::CLOCK_MODE_REAL, v1::PlanningLatency::CHARGE_MEASURED, 0.0, 0.0, "planning_latency.charge: measured needs clock VIRTUAL"},
      {v1::CLOCK_MODE_VIRTUAL, v1::PlanningLatency::CHARGE_FIXED, -1.0, 0.0, "planning_latency.replan_s: -1 is not a time"},
      {v1::CLOCK_MODE_VIRTUAL, v1::PlanningLatency::CHARGE_FIXED, 0.0, 1e9, "planning_latency.action_s: 1e+09 is not a time in [0, 600] s"},
      {v1::CLOCK_MODE_VIRTUAL, static_cast<v1::PlanningLatency::Charge>(9), 0.0, 0.0, "planning_latency.charge: unknown enum value 9"},
  };
  auto start = [&](const Case& c, v1::StartExecutionResponse* response) {
    v1::StartExecutionRequest request;
    request.mutable_mosaic();
    request.set_clock(c.clock);
    request.mutable_planning_latency()->set_charge(c.charge);
    request.mutable_planning_latency()->set_replan_s(c.replan_s);
    request.mutable_planning_latency()->set_action_s(c.action_s);
    return executions_->StartExecution(CallContext(60).get(), request, response);
  };
  for (const Case& c : refused) {
    v1::StartExecutionResponse response;
    const grpc::Status status = start(c, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.names;
    EXPECT_THAT(status.error_message(), HasSubstr(c.names));
  }
  v1::ListExecutionsResponse listed;
  ASSERT_TRUE(executions_->ListExecutions(CallContext(kCallS).get(), {}, &listed).ok());
  EXPECT_EQ(listed.executions_size(), 0) << "nothing stored";

  v1::StartExecutionResponse response;
  const grpc::Status status = start({v1::CLOCK_MODE_VIRTUAL, v1::PlanningLatency::CHARGE_FIXED, 1.0, 2.5, ""}, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  Worker robot(*executions_, response.execution().id(), "robot");
  std::optional<v1::ConnectWorkerResponse> dispatch = robot.Next();
  ASSERT_TRUE(dispatch.has_value());
  ASSERT_FALSE(dispatch->task_id().empty());
  // Dispatched at 0 s: it may start once its action is planned, 2.5 s on.
  EXPECT_GE(dispatch->start_window().lower_s(), 2.5);
  EXPECT_EQ(Get(response.execution().id()).metrics().planning_latency_s(), 2.5);
}

// A start plans (the duration estimate, the plan, PRECOMPUTED's offline paths: seconds on mosaic-16)
// without holding the service's lock: reads issued meanwhile are answered before it returns, and a second
// start is refused at once, naming the one under way.
TEST_F(ExecutionServiceTest, CallsAreAnsweredWhileAStartPlans) {
  ASSERT_TRUE(ImportDataScene(server_->channel(), "scenes/mosaic-16.json").ok());
  const v1::Execution earlier = StartMosaic();
  v1::CancelExecutionRequest cancel;
  cancel.set_execution_id(earlier.id());
  v1::CancelExecutionResponse cancelled;
  ASSERT_TRUE(executions_->CancelExecution(CallContext(kCallS).get(), cancel, &cancelled).ok());
  ASSERT_TRUE(ImportDataScene(server_->channel(), "scenes/mosaic-16.json").ok());  // a new estimate to make

  using Clock = std::chrono::steady_clock;
  Clock::time_point start_returned;
  grpc::Status start_status;
  std::thread start([&] {
    v1::StartExecutionRequest request;
    request.mutable_mosaic();
    request.set_clock(v1::CLOCK_MODE_VIRTUAL);
    request.set_action_strategy(v1::ACTION_STRATEGY_PRECOMPUTED);
    v1::StartExecutionResponse response;
    start_status = executions_->StartExecution(CallContext(120).get(), request, &response);
    start_returned = Clock::now();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::vector<Clock::time_point> answered;
  grpc::Status second;
  for (int i = 0; i < 3; ++i) {
    v1::GetExecutionRequest get;
    get.set_execution_id(earlier.id());
    v1::GetExecutionResponse got;
    ASSERT_TRUE(executions_->GetExecution(CallContext(kCallS).get(), get, &got).ok());
    v1::ListExecutionsResponse listed;
    ASSERT_TRUE(executions_->ListExecutions(CallContext(kCallS).get(), {}, &listed).ok());
    answered.push_back(Clock::now());
  }
  StartMosaic(&second);
  answered.push_back(Clock::now());
  start.join();
  ASSERT_TRUE(start_status.ok()) << start_status.error_message();
  EXPECT_EQ(second.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(second.error_message(), HasSubstr("being started"));
  for (const Clock::time_point& at : answered) EXPECT_LT(at, start_returned) << "a call waited for the start's planning";
}

// Watchers past the cap are refused; a watcher that reads late still ends on the final state (it is sent
// the latest snapshot, LatestUpdate); ended executions leave memory and are read from the store, whole.
TEST_F(ExecutionServiceTest, WatchersAreCappedAndASlowOneGetsTheLatestSnapshot) {
  RestartWith({"--max-execution-watchers", "2", "--kept-ended-executions", "0"});
  if (HasFatalFailure()) return;
  const v1::Execution started = StartMosaic();
  v1::WatchExecutionRequest watch;
  watch.set_execution_id(started.id());
  auto slow_context = CallContext(120);
  auto slow = executions_->WatchExecution(slow_context.get(), watch);
  v1::WatchExecutionResponse update;
  ASSERT_TRUE(slow->Read(&update));
  auto second_context = CallContext(120);
  auto second = executions_->WatchExecution(second_context.get(), watch);
  ASSERT_TRUE(second->Read(&update));
  {
    auto third_context = CallContext(kCallS);
    auto third = executions_->WatchExecution(third_context.get(), watch);
    EXPECT_FALSE(third->Read(&update));
    const grpc::Status refused = third->Finish();
    EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_THAT(refused.error_message(), HasSubstr("2 WatchExecution streams"));
  }
  second_context->TryCancel();
  while (second->Read(&update)) {
  }
  second->Finish();

  Script script;
  Drive(started, script);
  const v1::Execution done = Get(started.id());
  ASSERT_EQ(done.state(), v1::EXECUTION_STATE_SUCCEEDED);
  int updates = 0;
  v1::WatchExecutionResponse last;
  while (slow->Read(&update)) {
    ++updates;
    last = update;
  }
  EXPECT_TRUE(slow->Finish().ok());
  EXPECT_GT(updates, 0);
  EXPECT_EQ(last.execution().state(), v1::EXECUTION_STATE_SUCCEEDED);
  for (auto& [id, worker] : script.workers) worker->Close();

  // Kept 0 ended executions: this one is read from the store, still whole.
  const v1::Execution stored = Get(started.id());
  EXPECT_EQ(stored.state(), v1::EXECUTION_STATE_SUCCEEDED);
  EXPECT_EQ(stored.history_size(), done.history_size());
  // It leaves memory at the service's next tick.
  std::string description;
  for (int i = 0; i < 100 && description != "stored state"; ++i) {
    auto stored_context = CallContext(kCallS);
    auto stored_watch = executions_->WatchExecution(stored_context.get(), watch);
    ASSERT_TRUE(stored_watch->Read(&update));
    description = update.description();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(description, "stored state") << "still held in memory";
}

// ConnectWorker streams are capped (ExecutionServiceOptions::max_worker_streams, 64): past 64 open at once
// (idle ones that never name their worker included), a stream is refused at once, naming the cap.
TEST_F(ExecutionServiceTest, WorkerStreamsPastTheCapAreRefused) {
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<WorkerStream>> idle;
  for (int i = 0; i < 64; ++i) {
    contexts.push_back(CallContext(60));
    idle.push_back(executions_->ConnectWorker(contexts.back().get()));
    idle.back()->WaitForInitialMetadata();
  }
  auto context = CallContext(kCallS);
  auto refused = executions_->ConnectWorker(context.get());
  v1::ConnectWorkerResponse response;
  EXPECT_FALSE(refused->Read(&response));
  const grpc::Status status = refused->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(status.error_message(), HasSubstr("64 ConnectWorker streams"));
  for (auto& c : contexts) c->TryCancel();
  for (auto& stream : idle) stream->Finish();
}

// The cube a worker names is checked against the task's slot before anything changes; a refusal says why
// and the worker may report again.
TEST_F(ExecutionServiceTest, AFinishedReportNamingACubeTheSlotCannotTakeIsRefusedAndTheRightOneIsTaken) {
  const v1::Execution started = StartMosaic();
  Worker robot(*executions_, started.id(), "robot");
  Worker human(*executions_, started.id(), "human");
  auto dispatch = human.NextDispatch();
  ASSERT_TRUE(dispatch.has_value());
  ASSERT_FALSE(dispatch->stop());
  ASSERT_GT(dispatch->object_choices_size(), 0);
  const std::string task = dispatch->task_id();
  const std::string slot = task.substr(task.find('_') + 1);
  v1::GetSceneResponse scene;
  ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &scene).ok());
  std::string required;
  for (const auto& s : scene.scene().slots()) {
    if (s.label() == slot) required = s.required_tags().at("color");
  }
  std::string wrong_colour;
  for (const auto& object : scene.scene().objects()) {
    if (object.tags().at("color") != required && wrong_colour.empty()) wrong_colour = object.id();
  }
  ASSERT_FALSE(wrong_colour.empty());
  // The robot's first dispatch, if it has one, takes a cube too: the human may not name it.
  auto robot_dispatch = robot.NextDispatch();
  ASSERT_TRUE(robot_dispatch.has_value());
  human.Send(v1::TASK_EVENT_KIND_STARTED, task, 0.0, {}, 1);
  ASSERT_EQ(human.AnswerTo(1)->acknowledged_sequence(), 1u);
  const size_t history = Get(started.id()).history_size();
  struct Case {
    std::string object;
    grpc::StatusCode code;
    std::string words;
  };
  std::vector<Case> cases = {{wrong_colour, grpc::StatusCode::INVALID_ARGUMENT, "requires {color=" + required + "}"},
                             {"cube-that-is-not-there", grpc::StatusCode::INVALID_ARGUMENT, "is no object of the scene"}};
  // The robot's cube, when the slot would accept its colour.
  for (const auto& object : scene.scene().objects()) {
    if (object.id() == robot_dispatch->object_id() && object.tags().at("color") == required) {
      cases.push_back({object.id(), grpc::StatusCode::FAILED_PRECONDITION, "taken by task " + robot_dispatch->task_id()});
    }
  }
  std::uint64_t sequence = 2;
  for (const Case& c : cases) {
    human.Send(v1::TASK_EVENT_KIND_FINISHED, task, 1.0, c.object, sequence);
    auto answer = human.AnswerTo(sequence++);
    ASSERT_TRUE(answer.has_value()) << c.object;
    ASSERT_TRUE(answer->has_rejected()) << c.object << " was taken";
    EXPECT_EQ(answer->rejected().code(), static_cast<int>(c.code)) << answer->rejected().message();
    EXPECT_THAT(answer->rejected().message(), HasSubstr(c.words));
    EXPECT_EQ(Get(started.id()).history_size(), history) << c.object << " changed the history";
  }
  v1::GetSceneResponse unchanged;
  ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &unchanged).ok());
  for (const auto& s : unchanged.scene().slots()) {
    if (s.label() == slot) {
      EXPECT_TRUE(s.filled_by().empty()) << "slot " << slot << " holds " << s.filled_by();
    }
  }
  // The cube it was offered is taken, and recorded in its slot.
  human.Send(v1::TASK_EVENT_KIND_FINISHED, task, 1.0, dispatch->object_choices(0), sequence);
  auto answer = human.AnswerTo(sequence);
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->acknowledged_sequence(), sequence) << answer->rejected().message();
  EXPECT_EQ(Task(Get(started.id()), task)->object_id(), dispatch->object_choices(0));
}

// A worker whose stream the stop went to may never have read it (a half-open peer): connecting again after
// the end, it is told to stop at once, and nothing else. (The simulated cell's robot, idle once its last
// task was done, waited for good on a new stream while the human ended the execution.)
TEST_F(ExecutionServiceTest, AWorkerThatReconnectsAfterTheEndIsToldToStop) {
  const v1::Execution started = StartMosaic();
  Worker robot(*executions_, started.id(), "robot");
  v1::CancelExecutionRequest cancel;
  cancel.set_execution_id(started.id());
  v1::CancelExecutionResponse cancelled;
  ASSERT_TRUE(executions_->CancelExecution(CallContext(kCallS).get(), cancel, &cancelled).ok());
  ASSERT_TRUE(robot.NextStop().has_value()) << "the first stream is told to stop";
  Worker again(*executions_, started.id(), "robot");
  const std::optional<v1::ConnectWorkerResponse> first = again.Next();
  ASSERT_TRUE(first.has_value()) << "nothing was sent to the worker that reconnected after the end";
  EXPECT_TRUE(first->stop());
  EXPECT_THAT(first->stop_reason(), HasSubstr("CANCELLED"));
  EXPECT_TRUE(first->task_id().empty()) << "no dispatch of an ended execution: " << first->task_id();
  EXPECT_TRUE(again.Close().ok());
}

// A worker whose stream dropped (or went silent) between a dispatch and its start gets the dispatch again
// on its new stream, which replaces the old one; a report sent again is answered, not taken twice.
TEST_F(ExecutionServiceTest, AReconnectingWorkerTakesOverItsIdAndGetsItsDispatchAgain) {
  const v1::Execution started = StartMosaic();
  Worker first(*executions_, started.id(), "robot");
  auto dispatch = first.NextDispatch();
  ASSERT_TRUE(dispatch.has_value());
  ASSERT_FALSE(dispatch->stop());
  // The old stream stays open, as a half-open one would: the new one takes over all the same.
  Worker second(*executions_, started.id(), "robot");
  auto again = second.NextDispatch();
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->task_id(), dispatch->task_id());
  EXPECT_EQ(again->object_id(), dispatch->object_id());
  EXPECT_EQ(again->movements_size(), dispatch->movements_size());
  // The server ends the old stream (it may be a peer that is gone), saying why.
  const grpc::Status ended = first.Close();
  EXPECT_EQ(ended.error_code(), grpc::StatusCode::ABORTED);
  EXPECT_THAT(ended.error_message(), HasSubstr("on a newer stream, which replaces this one"));

  second.Send(v1::TASK_EVENT_KIND_STARTED, dispatch->task_id(), 0.0, {}, 1);
  ASSERT_EQ(second.AnswerTo(1)->acknowledged_sequence(), 1u);
  const int starts = Count(Get(started.id()), v1::EXECUTION_EVENT_KIND_STARTED);
  // Its answer lost, the worker sends it again on a third stream: answered, not taken twice.
  second.Abandon();
  Worker third(*executions_, started.id(), "robot");
  third.Send(v1::TASK_EVENT_KIND_STARTED, dispatch->task_id(), 0.0, {}, 1);
  auto answer = third.AnswerTo(1);
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->acknowledged_sequence(), 1u) << answer->rejected().message();
  EXPECT_EQ(Count(Get(started.id()), v1::EXECUTION_EVENT_KIND_STARTED), starts);
  // A running task is not sent again; a new report with a reused number is a new report.
  third.Send(v1::TASK_EVENT_KIND_FINISHED, dispatch->task_id(), 2.0, dispatch->object_id(), 1);
  answer = third.AnswerTo(1);
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->acknowledged_sequence(), 1u) << answer->rejected().message();
  EXPECT_EQ(Task(Get(started.id()), dispatch->task_id())->status(), v1::TASK_STATUS_DONE);
}

// An acknowledgement means stored: a report the store cannot take is answered UNAVAILABLE, and sent again
// once it can, it is answered and kept across a restart.
TEST_F(ExecutionServiceTest, AReportIsAcknowledgedOnlyOnceItIsStored) {
  const v1::Execution started = StartMosaic();
  std::string task;
  {
    Worker robot(*executions_, started.id(), "robot");
    auto dispatch = robot.NextDispatch();
    ASSERT_TRUE(dispatch.has_value());
    task = dispatch->task_id();
    {
      SQLite::Database other((directory_.path() / "tandem.db").string(), SQLite::OPEN_READWRITE);
      other.exec("BEGIN EXCLUSIVE");
      robot.Send(v1::TASK_EVENT_KIND_STARTED, task, 0.0, {}, 1);
      auto refused = robot.AnswerTo(1);
      ASSERT_TRUE(refused.has_value());
      ASSERT_TRUE(refused->has_rejected()) << "acknowledged while the store could not write";
      EXPECT_EQ(refused->rejected().code(), static_cast<int>(grpc::StatusCode::UNAVAILABLE));
      EXPECT_THAT(refused->rejected().message(), HasSubstr("send it again"));
      other.exec("ROLLBACK");
    }
    robot.Send(v1::TASK_EVENT_KIND_STARTED, task, 0.0, {}, 1);
    auto answer = robot.AnswerTo(1);
    ASSERT_TRUE(answer.has_value());
    EXPECT_EQ(answer->acknowledged_sequence(), 1u) << answer->rejected().message();
    EXPECT_EQ(Count(Get(started.id()), v1::EXECUTION_EVENT_KIND_STARTED), 1);
    // Its FINISHED while the store cannot write: not acknowledged, and its cube is not placed either.
    const std::string slot = task.substr(std::string("PickPlace_").size());
    const double done_at = std::max(0.0, dispatch->end_window().lower_s());
    {
      SQLite::Database other((directory_.path() / "tandem.db").string(), SQLite::OPEN_READWRITE);
      other.exec("BEGIN EXCLUSIVE");
      robot.Send(v1::TASK_EVENT_KIND_FINISHED, task, done_at, {}, 2);
      auto refused = robot.AnswerTo(2);
      ASSERT_TRUE(refused.has_value());
      ASSERT_TRUE(refused->has_rejected()) << "acknowledged while the store could not write";
      EXPECT_EQ(refused->rejected().code(), static_cast<int>(grpc::StatusCode::UNAVAILABLE));
      // Reads go on under the held lock: the placement is not stored (nor its event, as the restart below
      // shows: one FINISHED).
      EXPECT_EQ(SlotFiller(slot), "") << "placed without its event";
      other.exec("ROLLBACK");
    }
    // The lock gone, the taken report is stored with its effect at the next step (the server's own retry)
    // or at its resend, which is acknowledged either way.
    robot.Send(v1::TASK_EVENT_KIND_FINISHED, task, done_at, {}, 2);
    answer = robot.AnswerTo(2);
    ASSERT_TRUE(answer.has_value());
    EXPECT_EQ(answer->acknowledged_sequence(), 2u) << answer->rejected().message();
    EXPECT_EQ(SlotFiller(slot), dispatch->object_id());
    EXPECT_EQ(Count(Get(started.id()), v1::EXECUTION_EVENT_KIND_FINISHED), 1);
  }
  executions_.reset();
  scenes_.reset();
  server_->Kill();
  server_ = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log");
  ASSERT_NE(server_, nullptr);
  executions_ = v1::ExecutionService::NewStub(server_->channel());
  const v1::Execution after = Get(started.id());
  EXPECT_EQ(after.state(), v1::EXECUTION_STATE_INTERRUPTED);
  EXPECT_EQ(Count(after, v1::EXECUTION_EVENT_KIND_STARTED), 1) << "the acknowledged report survived the crash";
  EXPECT_EQ(Count(after, v1::EXECUTION_EVENT_KIND_FINISHED), 1);
  scenes_ = v1::SceneService::NewStub(server_->channel());
  EXPECT_FALSE(SlotFiller(task.substr(std::string("PickPlace_").size())).empty()) << "the placement survived the crash";
}

TEST_F(ExecutionServiceTest, ALateHumanIsReplannedAroundOnceAndTheMosaicStillFills) {
  const v1::Execution started = StartMosaic();
  std::string late;  // the human's first task, which runs 3 s past its longest duration
  double longest = 0.0;
  for (const auto& timeline : started.plan().timelines()) {
    if (timeline.worker_id() != "human" || timeline.tokens().empty()) continue;
    late = timeline.tokens(0).value();
    longest = timeline.tokens(0).duration().upper_s();
  }
  ASSERT_FALSE(late.empty());
  Script script;
  script.duration = [&](const std::string&, const std::string& task, double expected) {
    return task == late ? longest + 3.0 : expected;
  };
  Drive(started, script);
  const v1::Execution done = Get(started.id());
  ASSERT_EQ(done.state(), v1::EXECUTION_STATE_SUCCEEDED) << done.failure();
  // One replan for the late human; the others (if any) let a robot task blocked beside a human wait for it.
  int for_the_late_human = 0;
  for (const auto& event : done.history()) {
    if (event.kind() != v1::EXECUTION_EVENT_KIND_REPLANNED) continue;
    if (event.detail().find("waits for the human tasks under way") == std::string::npos) ++for_the_late_human;
  }
  EXPECT_EQ(for_the_late_human, 1);
  EXPECT_EQ(Count(done, v1::EXECUTION_EVENT_KIND_OVERRUN), 1);
  ExpectEverySlotFilledRight();
}

TEST_F(ExecutionServiceTest, ARefusedTaskMovesToTheRobot) {
  const v1::Execution started = StartMosaic();
  std::string shared;  // a blue task the plan gives the human
  for (const auto& timeline : started.plan().timelines()) {
    if (timeline.worker_id() != "human") continue;
    for (const auto& token : timeline.tokens()) {
      const std::string slot = token.value().substr(std::string("PickPlace_").size());
      if (slot == "A1" || slot == "B1" || slot == "B2" || slot == "B3" || slot == "C3") shared = token.value();
    }
  }
  ASSERT_FALSE(shared.empty()) << "the plan gives the human no blue task";
  Script script;
  script.refusing = {shared};
  Drive(started, script);
  const v1::Execution done = Get(started.id());
  ASSERT_EQ(done.state(), v1::EXECUTION_STATE_SUCCEEDED) << done.failure();
  EXPECT_EQ(Task(done, shared)->worker_id(), "robot");
  EXPECT_EQ(Count(done, v1::EXECUTION_EVENT_KIND_REFUSED), 1);
  EXPECT_EQ(Count(done, v1::EXECUTION_EVENT_KIND_REALLOCATED), 1);
  ExpectEverySlotFilledRight();
}

TEST_F(ExecutionServiceTest, ACubeMovedMidExecutionIsPickedWhereItNowIs) {
  const v1::Execution started = StartMosaic();
  auto robot_service = v1::RobotService::NewStub(server_->channel());
  std::string moved;
  int checked = 0;
  Script script;
  script.on_dispatch = [&](const std::string& worker, const v1::ConnectWorkerResponse& dispatch) {
    if (worker != "robot") return;
    if (moved.empty()) {
      // After the first robot dispatch, move an orange cube it does not pick to another spot of the table.
      moved = dispatch.object_id() == "cube-orange-02" ? "cube-orange-01" : "cube-orange-02";
      v1::UpdateObjectRequest update;
      update.mutable_object()->set_id(moved);
      auto* position = update.mutable_object()->mutable_pose()->mutable_position();
      position->set_x(0.4);
      position->set_y(0.30);
      position->set_z(0.775);
      update.mutable_object()->mutable_pose()->mutable_orientation()->set_w(1.0);
      update.mutable_update_mask()->add_paths("pose");
      v1::UpdateObjectResponse updated;
      const grpc::Status status = scenes_->UpdateObject(CallContext(kCallS).get(), update, &updated);
      ASSERT_TRUE(status.ok()) << status.error_message();
      return;
    }
    if (dispatch.object_id() != moved) return;
    // Its pick puts the tool over the cube's new place.
    for (const auto& movement : dispatch.movements()) {
      if (movement.name() != "pick") continue;
      v1::ComputeFkRequest fk;
      *fk.mutable_configuration() = movement.goal();
      v1::ComputeFkResponse tool;
      ASSERT_TRUE(robot_service->ComputeFk(CallContext(kCallS).get(), fk, &tool).ok());
      EXPECT_NEAR(tool.tool().pose().position().x(), 0.4, 0.02);
      EXPECT_NEAR(tool.tool().pose().position().y(), 0.30, 0.02);
      ++checked;
    }
  };
  Drive(started, script);
  const v1::Execution done = Get(started.id());
  ASSERT_EQ(done.state(), v1::EXECUTION_STATE_SUCCEEDED) << done.failure();
  EXPECT_EQ(checked, 1) << "the moved cube " << moved << " was picked once, from where it was moved to";
  ExpectEverySlotFilledRight();
}

// The cube a dispatched robot action picks, moved under it: the action is withdrawn (its worker told, an
// event), and the task comes again with a grasp where the cube now is.
TEST_F(ExecutionServiceTest, ACubeMovedUnderADispatchedRobotActionWithdrawsItAndDispatchesItAgain) {
  // The robot alone: dispatched again, the task waits for no human task, which nobody here does.
  const v1::Execution started = StartRobotAlone();
  Worker robot(*executions_, started.id(), "robot");
  auto dispatch = robot.NextDispatch();
  ASSERT_TRUE(dispatch.has_value());
  ASSERT_FALSE(dispatch->stop());
  const std::string task = dispatch->task_id();
  robot.Send(v1::TASK_EVENT_KIND_STARTED, task, 0.0, {}, 1);
  ASSERT_EQ(robot.AnswerTo(1)->acknowledged_sequence(), 1u);
  v1::GetObjectRequest get;
  get.set_id(dispatch->object_id());
  v1::GetObjectResponse cube;
  ASSERT_TRUE(scenes_->GetObject(CallContext(kCallS).get(), get, &cube).ok());
  v1::UpdateObjectRequest update;
  *update.mutable_object() = cube.object();
  update.mutable_object()->mutable_pose()->mutable_position()->set_x(cube.object().pose().position().x() + 0.07);
  update.mutable_update_mask()->add_paths("pose");
  v1::UpdateObjectResponse updated;
  ASSERT_TRUE(scenes_->UpdateObject(CallContext(kCallS).get(), update, &updated).ok());

  std::optional<v1::ConnectWorkerResponse> message;
  while ((message = robot.Next()) && message->withdrawn_task_id().empty() && !message->stop()) {
  }
  ASSERT_TRUE(message.has_value()) << "the robot was never told";
  EXPECT_EQ(message->withdrawn_task_id(), task);
  EXPECT_THAT(message->withdrawn_reason(), HasSubstr("moved 70 mm"));
  const v1::Execution after = WaitFor(started.id(), task, v1::TASK_STATUS_DISPATCHED);
  EXPECT_EQ(Count(after, v1::EXECUTION_EVENT_KIND_WITHDRAWN), 1);
  // The old run's end is refused; the new dispatch grasps where the cube is now, if it takes that cube.
  robot.Send(v1::TASK_EVENT_KIND_FINISHED, task, 3.0, dispatch->object_id(), 2);
  auto refused = robot.AnswerTo(2);
  ASSERT_TRUE(refused.has_value());
  EXPECT_TRUE(refused->has_rejected());
  auto again = robot.NextDispatch();
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->task_id(), task);
  if (again->object_id() == dispatch->object_id()) {
    auto robot_service = v1::RobotService::NewStub(server_->channel());
    for (const auto& movement : again->movements()) {
      if (movement.name() != "pick") continue;
      v1::ComputeFkRequest fk;
      *fk.mutable_configuration() = movement.goal();
      v1::ComputeFkResponse tool;
      ASSERT_TRUE(robot_service->ComputeFk(CallContext(kCallS).get(), fk, &tool).ok());
      EXPECT_NEAR(tool.tool().pose().position().x(), update.object().pose().position().x(), 0.02);
    }
  }
}

// Where a dispatched robot task's tool goes is part of the execution, for a console to draw: the path starts
// where its first trajectory starts and passes through its grasp; a human's task has none, nor a done one.
TEST_F(ExecutionServiceTest, ADispatchedRobotTaskCarriesTheToolPathOfItsAction) {
  const v1::Execution started = StartMosaic();
  Worker robot(*executions_, started.id(), "robot");
  auto dispatch = robot.NextDispatch();
  ASSERT_TRUE(dispatch.has_value());
  ASSERT_FALSE(dispatch->stop());
  auto robot_service = v1::RobotService::NewStub(server_->channel());
  const auto tool_at = [&](const v1::RobotConfiguration& configuration) {
    v1::ComputeFkRequest fk;
    *fk.mutable_configuration() = configuration;
    v1::ComputeFkResponse tool;
    EXPECT_TRUE(robot_service->ComputeFk(CallContext(kCallS).get(), fk, &tool).ok());
    return tool.tool().pose().position();
  };
  const auto distance = [](const v1::Vector3& a, const v1::Vector3& b) {
    return std::hypot(a.x() - b.x(), a.y() - b.y(), a.z() - b.z());
  };
  v1::GetExecutionRequest get;
  get.set_execution_id(started.id());
  v1::GetExecutionResponse got;
  ASSERT_TRUE(executions_->GetExecution(CallContext(kCallS).get(), get, &got).ok());
  const v1::TaskProgress* task = nullptr;
  for (const v1::TaskProgress& t : got.execution().tasks()) {
    if (t.task_id() == dispatch->task_id()) task = &t;
    if (t.worker_id() != "robot") {
      EXPECT_EQ(t.tool_path_size(), 0) << t.task_id();
    }
  }
  ASSERT_NE(task, nullptr);
  ASSERT_GE(task->tool_path_size(), 2);
  EXPECT_LE(task->tool_path_size(), 256);
  const v1::Movement& first = dispatch->movements(0);
  v1::RobotConfiguration start;
  *start.mutable_joint_names() = first.trajectory().joint_names();
  *start.mutable_positions() = first.trajectory().points(0).positions();
  EXPECT_LT(distance(task->tool_path(0), tool_at(start)), 1e-6);
  bool grasped = false;
  for (const v1::Movement& movement : dispatch->movements()) {
    if (movement.name() != "pick") continue;
    grasped = true;
    const v1::Vector3 grasp = tool_at(movement.goal());
    double nearest = 1e9;
    for (const v1::Vector3& point : task->tool_path()) nearest = std::min(nearest, distance(point, grasp));
    EXPECT_LT(nearest, 0.03) << "the path passes through the grasp";
  }
  EXPECT_TRUE(grasped) << "the action has a pick movement";

  robot.Send(v1::TASK_EVENT_KIND_STARTED, dispatch->task_id(), 0.1, {}, 1);
  ASSERT_EQ(robot.AnswerTo(1)->acknowledged_sequence(), 1u);
  robot.Send(v1::TASK_EVENT_KIND_FINISHED, dispatch->task_id(), 6.0, dispatch->object_id(), 2);
  ASSERT_EQ(robot.AnswerTo(2)->acknowledged_sequence(), 2u);
  ASSERT_TRUE(executions_->GetExecution(CallContext(kCallS).get(), get, &got).ok());
  for (const v1::TaskProgress& t : got.execution().tasks()) {
    if (t.task_id() == dispatch->task_id()) {
      EXPECT_EQ(t.tool_path_size(), 0) << "done: no path to draw";
    }
  }
}

// A worker connected but silent about its dispatch (its screen off) does not hold the task for good: past
// --dispatch-timeout (execution time) the task is taken back, with an event, and re-allocated.
TEST_F(ExecutionServiceTest, ADispatchNobodyStartsIsTakenBackAfterTheDispatchTimeout) {
  RestartWith({"--dispatch-timeout", "3"});
  if (HasFatalFailure()) return;
  const v1::Execution started = StartMosaic();
  Worker robot(*executions_, started.id(), "robot");
  auto dispatch = robot.NextDispatch();
  ASSERT_TRUE(dispatch.has_value());
  ASSERT_FALSE(dispatch->stop());
  // Time moves (heartbeats) and the robot never starts it.
  for (std::uint64_t t = 1; t <= 4; ++t) {
    robot.Send(v1::TASK_EVENT_KIND_UNSPECIFIED, "", static_cast<double>(t), {}, t);
    ASSERT_TRUE(robot.AnswerTo(t).has_value());
  }
  const v1::Execution after = Get(started.id());
  const bool taken_back = std::any_of(after.history().begin(), after.history().end(), [&](const v1::ExecutionEvent& e) {
    return e.kind() == v1::EXECUTION_EVENT_KIND_REFUSED && e.task_id() == dispatch->task_id() &&
           e.detail().find("not started within 3 s of its dispatch") != std::string::npos;
  });
  EXPECT_TRUE(taken_back) << dispatch->task_id() << " is still held by its silent worker; history:" << HistoryText(after);
}

// A robot that failed its task says where it stands: that is recorded, and its next action starts there.
TEST_F(ExecutionServiceTest, ARobotsFailedReportRecordsWhereItStandsAndItsNextActionStartsThere) {
  const v1::Execution started = StartRobotAlone();
  Worker robot(*executions_, started.id(), "robot");
  auto dispatch = robot.NextDispatch();
  ASSERT_TRUE(dispatch.has_value());
  ASSERT_FALSE(dispatch->stop());
  // Started, its cube is the robot's: GRASPED in the scene; stopped short, it is free again.
  auto state_of = [&](const std::string& object_id) {
    v1::GetObjectRequest get;
    get.set_id(object_id);
    v1::GetObjectResponse got;
    EXPECT_TRUE(scenes_->GetObject(CallContext(kCallS).get(), get, &got).ok()) << object_id;
    return got.object().state();
  };
  ASSERT_FALSE(dispatch->object_id().empty());
  EXPECT_EQ(state_of(dispatch->object_id()), v1::OBJECT_STATE_FREE);
  robot.Send(v1::TASK_EVENT_KIND_STARTED, dispatch->task_id(), 0.0, {}, 1);
  ASSERT_EQ(robot.AnswerTo(1)->acknowledged_sequence(), 1u);
  EXPECT_EQ(state_of(dispatch->object_id()), v1::OBJECT_STATE_GRASPED);
  // It stopped at the goal of its first movement.
  ASSERT_GT(dispatch->movements_size(), 0);
  const v1::RobotConfiguration stands = dispatch->movements(0).goal();
  v1::ConnectWorkerRequest failed;
  failed.set_execution_id(started.id());
  failed.set_worker_id("robot");
  failed.set_task_id(dispatch->task_id());
  failed.set_event(v1::TASK_EVENT_KIND_FAILED);
  failed.set_time_s(1.0);
  failed.set_message("gripper fault");
  failed.set_sequence(2);
  *failed.mutable_robot_configuration() = stands;
  // A configuration the robot cannot have is refused, and nothing is taken.
  v1::ConnectWorkerRequest impossible = failed;
  impossible.mutable_robot_configuration()->set_positions(0, 1e9);
  impossible.set_sequence(3);
  robot.Write(impossible);
  auto refused = robot.AnswerTo(3);
  ASSERT_TRUE(refused.has_value());
  EXPECT_TRUE(refused->has_rejected());
  EXPECT_THAT(refused->rejected().message(), HasSubstr("robot_configuration"));
  robot.Write(failed);
  auto answer = robot.AnswerTo(2);
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->acknowledged_sequence(), 2u) << answer->rejected().message();
  EXPECT_EQ(state_of(dispatch->object_id()), v1::OBJECT_STATE_FREE);
  v1::GetSceneResponse scene;
  ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &scene).ok());
  ASSERT_EQ(scene.scene().robot().positions_size(), stands.positions_size());
  for (int j = 0; j < stands.positions_size(); ++j) {
    EXPECT_NEAR(scene.scene().robot().positions(j), stands.positions(j), 1e-9) << stands.joint_names(j);
  }
  // Its next action (the same task given back, or another) starts where it stands. The robot alone may
  // do the task: given back, it waits out the retry wait first (the executive's default, 2 s).
  robot.Send(v1::TASK_EVENT_KIND_UNSPECIFIED, "", 3.5, {}, 4);
  ASSERT_TRUE(robot.AnswerTo(4).has_value());
  auto next = robot.NextDispatch();
  ASSERT_TRUE(next.has_value()) << HistoryText(Get(started.id()));
  ASSERT_FALSE(next->stop());
  ASSERT_GT(next->movements_size(), 0);
  for (const auto& movement : next->movements()) {
    if (movement.trajectory().points().empty()) continue;
    const auto& first = movement.trajectory().points(0);
    for (int j = 0; j < stands.positions_size(); ++j) EXPECT_NEAR(first.positions(j), stands.positions(j), 1e-6);
    break;
  }
  // Finished, its cube is placed.
  robot.Send(v1::TASK_EVENT_KIND_STARTED, next->task_id(), 3.5, {}, 5);
  ASSERT_EQ(robot.AnswerTo(5)->acknowledged_sequence(), 5u);
  EXPECT_EQ(state_of(next->object_id()), v1::OBJECT_STATE_GRASPED);
  robot.Send(v1::TASK_EVENT_KIND_FINISHED, next->task_id(), std::max(3.5, next->end_window().lower_s()), {}, 6);
  auto finished = robot.AnswerTo(6);
  ASSERT_TRUE(finished.has_value());
  EXPECT_EQ(finished->acknowledged_sequence(), 6u) << finished->rejected().message();
  EXPECT_EQ(state_of(next->object_id()), v1::OBJECT_STATE_PLACED);
}

// A worker's message is the worker's text, not the terminal's: the robot alone refuses its task with a
// message carrying a newline and escape sequences until the execution fails naming it, and `tandem exec
// get` shows that failure on one line, with no control character of the message reaching the screen.
TEST_F(ExecutionServiceTest, AWorkersMessageReachesTheTerminalEscaped) {
  const v1::Execution started = StartRobotAlone();
  const std::string hostile = "busy\n\x1b[2J\x1b[31mFAILED everything\r\x07";
  {
    Worker robot(*executions_, started.id(), "robot");
    std::uint64_t sequence = 1;
    double now_s = 0.0;
    for (int attempt = 0; attempt < 12; ++attempt) {
      auto dispatch = robot.NextDispatch();
      ASSERT_TRUE(dispatch.has_value());
      if (dispatch->stop()) break;
      robot.Send(v1::TASK_EVENT_KIND_REFUSED, dispatch->task_id(), now_s, {}, sequence, hostile);
      ASSERT_TRUE(robot.AnswerTo(sequence++).has_value());
      if (Get(started.id()).state() != v1::EXECUTION_STATE_RUNNING) break;  // nothing is answered after the stop
      now_s += 3.0;  // past the retry wait: the task is given back to the robot, the only one who may do it
      robot.Send(v1::TASK_EVENT_KIND_UNSPECIFIED, "", now_s, {}, sequence);
      ASSERT_TRUE(robot.AnswerTo(sequence++).has_value());
    }
  }
  const v1::Execution failed = Get(started.id());
  ASSERT_EQ(failed.state(), v1::EXECUTION_STATE_FAILED) << HistoryText(failed);
  const CommandResult shown = RunCli({"--server", server_->address(), "exec", "get", started.id()});
  ASSERT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_THAT(shown.out, HasSubstr("busy"));
  for (const char control : {'\x1b', '\r', '\x07'}) {
    EXPECT_EQ(shown.out.find(control), std::string::npos) << "control character " << static_cast<int>(control);
  }
  EXPECT_THAT(shown.out, Not(ContainsRegex("\nFAILED everything"))) << "the message began a line of its own";
}

TEST_F(ExecutionServiceTest, AKilledServerReportsTheExecutionInterruptedWithItsHistory) {
  const v1::Execution started = StartMosaic();
  {
    Worker robot(*executions_, started.id(), "robot");
    auto dispatch = robot.Next();
    ASSERT_TRUE(dispatch.has_value());
    robot.Send(v1::TASK_EVENT_KIND_STARTED, dispatch->task_id(), 0.0);
    WaitFor(started.id(), dispatch->task_id(), v1::TASK_STATUS_RUNNING);
  }
  const v1::Execution before = Get(started.id());
  server_->Kill();
  server_ = ServerProcess::Start(directory_.path() / "tandem.db", directory_.path() / "server.log");
  ASSERT_NE(server_, nullptr);
  executions_ = v1::ExecutionService::NewStub(server_->channel());
  scenes_ = v1::SceneService::NewStub(server_->channel());
  const v1::Execution after = Get(started.id());
  EXPECT_EQ(after.state(), v1::EXECUTION_STATE_INTERRUPTED);
  EXPECT_THAT(after.failure(), HasSubstr("server stopped"));
  // Nothing acknowledged is forgotten: the history up to the kill, event by event.
  ASSERT_GE(after.history_size(), before.history_size());
  for (int i = 0; i < before.history_size(); ++i) {
    EXPECT_EQ(after.history(i).kind(), before.history(i).kind()) << i;
    EXPECT_EQ(after.history(i).task_id(), before.history(i).task_id()) << i;
  }
  EXPECT_EQ(Count(after, v1::EXECUTION_EVENT_KIND_STARTED), 1);
  // The cell is free: a new execution starts, with a new id, and the list has both.
  const v1::Execution next = StartMosaic();
  EXPECT_NE(next.id(), started.id());
  v1::ListExecutionsResponse listed;
  ASSERT_TRUE(executions_->ListExecutions(CallContext(kCallS).get(), {}, &listed).ok());
  ASSERT_EQ(listed.executions_size(), 2);
  EXPECT_EQ(listed.executions(1).state(), v1::EXECUTION_STATE_INTERRUPTED);
  v1::CancelExecutionRequest cancel;
  cancel.set_execution_id(started.id());
  v1::CancelExecutionResponse cancelled;
  EXPECT_EQ(executions_->CancelExecution(CallContext(kCallS).get(), cancel, &cancelled).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
}


TEST_F(ExecutionServiceTest, AWorkerThatReconnectsResumesAndOneThatStaysAwayHasItsTaskFailed) {
  RestartWith({"--worker-timeout", "0.5"});
  if (HasFatalFailure()) return;
  const v1::Execution started = StartRobotAlone();
  std::string task;
  {
    Worker robot(*executions_, started.id(), "robot");
    auto dispatch = robot.Next();
    ASSERT_TRUE(dispatch.has_value());
    task = dispatch->task_id();
    robot.Send(v1::TASK_EVENT_KIND_STARTED, task, 0.0);
    WaitFor(started.id(), task, v1::TASK_STATUS_RUNNING);
  }
  // Back within the timeout, the same worker id resumes its task.
  {
    Worker robot(*executions_, started.id(), "robot");
    robot.Send(v1::TASK_EVENT_KIND_FINISHED, task, 3.0);
    EXPECT_EQ(WaitFor(started.id(), task, v1::TASK_STATUS_DONE).state(), v1::EXECUTION_STATE_RUNNING);
    auto next = robot.Next();
    ASSERT_TRUE(next.has_value()) << HistoryText(Get(started.id()));
    task = next->task_id();
    robot.Send(v1::TASK_EVENT_KIND_STARTED, task, 3.0);
    WaitFor(started.id(), task, v1::TASK_STATUS_RUNNING);
  }
  // Away for longer: its running task is failed, and moved or the execution failed, named.
  v1::Execution after;
  for (int i = 0; i < 100; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    after = Get(started.id());
    if (Count(after, v1::EXECUTION_EVENT_KIND_FAILED) > 0) break;
  }
  ASSERT_EQ(Count(after, v1::EXECUTION_EVENT_KIND_FAILED), 1);
  for (const auto& event : after.history()) {
    if (event.kind() != v1::EXECUTION_EVENT_KIND_FAILED) continue;
    EXPECT_EQ(event.task_id(), task);
    EXPECT_THAT(event.detail(), HasSubstr("worker disconnected for more than 0.5 s"));
  }
  // Reallocated by the replan (to whichever worker it finds best: the robot may be back by then), or the
  // execution failed naming it.
  const bool moved = Count(after, v1::EXECUTION_EVENT_KIND_REALLOCATED) == 1 &&
                     Task(after, task)->status() == v1::TASK_STATUS_PENDING;
  const bool named = after.state() == v1::EXECUTION_STATE_FAILED && after.failure().find(task) != std::string::npos;
  EXPECT_TRUE(moved || named) << v1::ExecutionState_Name(after.state()) << " " << after.failure() << "; task " << task
                              << " now " << Task(after, task)->worker_id() << " "
                              << v1::TaskStatus_Name(Task(after, task)->status());
}


TEST_F(ExecutionServiceTest, PlansLearnTheDurationsExecutionsMeasured) {
  const v1::Execution started = StartMosaic();
  // The human takes 1.2 times the plan's expectation for every task, the robot as expected.
  Script script;
  std::map<std::string, double> took;
  script.duration = [&](const std::string& worker, const std::string& task, double expected) {
    const double duration = worker == "human" ? 1.2 * expected : expected;
    took[task] = duration;
    return duration;
  };
  Drive(started, script);
  ASSERT_EQ(Get(started.id()).state(), v1::EXECUTION_STATE_SUCCEEDED);
  const v1::Execution done = Get(started.id());

  // Empty the mosaic again (a new import; the durations are the cell's history, not the scene's), and plan
  // it with the durations learned.
  ASSERT_TRUE(ImportDataScene(server_->channel(), "scenes/mosaic-9.json").ok());
  auto planner = v1::PlannerService::NewStub(server_->channel());
  v1::PlanProcessRequest request;
  request.mutable_mosaic()->set_durations_from_history(true);
  request.set_time_budget_s(1.0);
  request.set_return_model(true);
  v1::PlanProcessResponse learned;
  ASSERT_TRUE(planner->PlanProcess(CallContext(kCallS).get(), request, &learned).ok());
  request.mutable_mosaic()->set_durations_from_history(false);
  v1::PlanProcessResponse estimated;
  ASSERT_TRUE(planner->PlanProcess(CallContext(kCallS).get(), request, &estimated).ok());
  // The server's history weighs the estimate as this many samples (process::DurationHistoryOptions): one
  // execution moves the durations part way to what it measured.
  constexpr double kPriorWeight = 3.0;
  // The robot's estimate is played beside the person at the pace they were measured at: the estimate that
  // PlanProcess with the history starts from.
  v1::EstimateDurationsRequest at_pace;
  at_pace.set_human_pace_from_history(true);
  std::optional<v1::DurationEstimate> paced;
  {
    auto context = CallContext(kCallS);
    auto reader = planner->EstimateDurations(context.get(), at_pace);
    v1::EstimateDurationsResponse update;
    while (reader->Read(&update)) {
      if (update.has_estimate()) paced = update.estimate();
    }
    ASSERT_TRUE(reader->Finish().ok());
  }
  ASSERT_TRUE(paced.has_value());
  // The nominal a duration of `estimated` starts from with the history: the robot's from the estimate at
  // the person's pace, the human's as estimated.
  const auto prior = [&](const std::string& task_id, const v1::TaskDuration& duration) {
    if (duration.worker_id() != "robot") return duration.nominal_s();
    for (const auto& task : paced->robot_tasks()) {
      if (task.task_id() == task_id) return task.nominal_s();
    }
    ADD_FAILURE() << task_id << " is not in the estimate";
    return duration.nominal_s();
  };
  // Per worker: the median (upper middle) over its observed tasks of took / prior, shrunk towards 1 by
  // the estimate's weight, as the server's.
  const auto Calibration = [&](const std::string& worker) {
    std::vector<double> ratios;
    for (const auto& task : done.tasks()) {
      if (task.worker_id() != worker) continue;
      for (const auto& model_task : estimated.model().tasks()) {
        if (model_task.id() != task.task_id()) continue;
        for (const auto& duration : model_task.durations()) {
          if (duration.worker_id() == worker)
            ratios.push_back(took.at(task.task_id()) / prior(task.task_id(), duration));
        }
      }
    }
    if (ratios.empty()) return 1.0;
    std::nth_element(ratios.begin(), ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2), ratios.end());
    const double n = static_cast<double>(ratios.size());
    return (kPriorWeight + n * ratios[ratios.size() / 2]) / (kPriorWeight + n);
  };
  // One sample per task: the person's pace is the human's calibration to the nearest step of 0.05 (either
  // one at a tie, such as (3 + 5 x 1.2) / 8, which rounding in floating point may take either way); 1.2
  // times as long as estimated, it is above 1.
  EXPECT_NEAR(paced->human_pace(), Calibration("human"), 0.025 + 1e-9);
  EXPECT_NEAR(paced->human_pace() / 0.05, std::round(paced->human_pace() / 0.05), 1e-9) << "a step of 0.05";
  EXPECT_GT(paced->human_pace(), 1.0);
  int checked = 0;
  for (const auto& task : done.tasks()) {
    for (int t = 0; t < learned.model().tasks_size(); ++t) {
      const auto& model_task = learned.model().tasks(t);
      if (model_task.id() != task.task_id()) continue;
      for (int d = 0; d < model_task.durations_size(); ++d) {
        const auto& duration = model_task.durations(d);
        if (duration.worker_id() == task.worker_id()) {
          // Observed once: the estimate and the sample, weighed 3 to 1; the bound holds the sample.
          const double sample = took.at(task.task_id());
          const double estimate = prior(task.task_id(), estimated.model().tasks(t).durations(d));
          EXPECT_NEAR(duration.nominal_s(), (kPriorWeight * estimate + sample) / (kPriorWeight + 1.0), 1e-6)
              << task.task_id();
          EXPECT_LE(std::abs(sample - duration.nominal_s()), duration.delta_s() + 1e-6) << task.task_id();
          ++checked;
        } else {
          // Not observed on that worker: the estimate, calibrated by what the worker's other tasks took.
          EXPECT_NEAR(
              duration.nominal_s(),
              prior(model_task.id(), estimated.model().tasks(t).durations(d)) * Calibration(duration.worker_id()), 1e-6)
              << task.task_id();
        }
      }
    }
  }
  EXPECT_EQ(checked, 9);
}


TEST_F(ExecutionServiceTest, ATaskRefusedByItsOnlyWorkerGoesBackToItAndARefusalThatPersistsFailsTheExecution) {
  {
    const v1::Execution started = StartMosaic();
    Script script;
    script.refusing = {"PickPlace_C1", "PickPlace_C1"};  // white: the human's only; the third offer is taken
    Drive(started, script);
    const v1::Execution done = Get(started.id());
    EXPECT_EQ(done.state(), v1::EXECUTION_STATE_SUCCEEDED) << done.failure();
    EXPECT_EQ(Count(done, v1::EXECUTION_EVENT_KIND_REFUSED), 2);
    EXPECT_EQ(Task(done, "PickPlace_C1")->worker_id(), "human");
  }
  ASSERT_TRUE(ImportDataScene(server_->channel(), "scenes/mosaic-9.json").ok());
  const v1::Execution started = StartMosaic();
  Script script;
  script.refusing = {"PickPlace_C1", "PickPlace_C1", "PickPlace_C1", "PickPlace_C1", "PickPlace_C1"};
  Drive(started, script);
  const v1::Execution done = Get(started.id());
  EXPECT_EQ(done.state(), v1::EXECUTION_STATE_FAILED);
  EXPECT_THAT(done.failure(), HasSubstr("task PickPlace_C1: refused by human"));
  EXPECT_THAT(done.failure(), HasSubstr("no other worker may do it (given back to human 4 times)"));
}


TEST_F(ExecutionServiceTest, ACubeTakenOutOfItsSlotReopensItsTask) {
  v1::GetSceneResponse initial;
  ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &initial).ok());
  const v1::Execution started = StartMosaic();
  std::string reopened;
  Script script;
  script.on_done = [&](const std::string& task) {
    if (!reopened.empty()) return;
    reopened = task;
    // Someone takes the cube out of the slot and puts it back where it came from.
    v1::GetSceneResponse now;
    ASSERT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), {}, &now).ok());
    const std::string slot = task.substr(std::string("PickPlace_").size());
    for (const auto& object : now.scene().objects()) {
      if (object.slot_label() != slot) continue;
      v1::UpdateObjectRequest update;
      for (const auto& original : initial.scene().objects()) {
        if (original.id() == object.id()) *update.mutable_object() = original;
      }
      update.mutable_update_mask()->add_paths("pose");
      update.mutable_update_mask()->add_paths("state");
      update.mutable_update_mask()->add_paths("slot_label");
      v1::UpdateObjectResponse updated;
      ASSERT_TRUE(scenes_->UpdateObject(CallContext(kCallS).get(), update, &updated).ok());
    }
    // The executive notices: the task is to be done again.
    for (int i = 0; i < 400; ++i) {
      const v1::Execution current = Get(started.id());  // Task() points into it
      const v1::TaskProgress* progress = Task(current, task);
      ASSERT_NE(progress, nullptr) << task;
      if (progress->status() != v1::TASK_STATUS_DONE) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ADD_FAILURE() << task << " was not reopened";
  };
  Drive(started, script);
  const v1::Execution done = Get(started.id());
  ASSERT_EQ(done.state(), v1::EXECUTION_STATE_SUCCEEDED) << done.failure();
  EXPECT_EQ(Count(done, v1::EXECUTION_EVENT_KIND_REOPENED), 1);
  int finished = 0;
  for (const auto& event : done.history()) {
    finished += event.kind() == v1::EXECUTION_EVENT_KIND_FINISHED && event.task_id() == reopened;
  }
  EXPECT_EQ(finished, 2) << reopened << " is done twice";
  ExpectEverySlotFilledRight();
}

}  // namespace
}  // namespace tandem::testing
