// The simulated cell over real gRPC: the real server on a loopback port with a real database file, the
// cell as its robot driver and human (client/cell, the library tandem-cell runs). A whole mosaic-9 run
// fills every slot with the right colour and its metrics add up; speed-and-separation monitoring slows and
// holds the robot near the mannequin and never moves it within the protective distance; a refusal and a
// moved cube are handled end to end; the virtual clock gives the same run for the same seed.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <thread>
#include <chrono>
#include <cmath>
#include <optional>

#include "client/cell/simulated_cell.h"
#include "core/common/shipped_data.h"
#include "proto/convert/json_files.h"
#include "proto/convert/scene_convert.h"
#include "tandem/v1/execution.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/server_process.h"
#include "tests/integration/worker_stream.h"
#include "tests/common/value_of.h"

namespace tandem::testing {
namespace {

using ::testing::HasSubstr;

// Calls of this suite get 60 s unless they say otherwise.
constexpr double kCallS = 60;

int Count(const v1::Execution& execution, v1::ExecutionEventKind kind) {
  return static_cast<int>(std::count_if(execution.history().begin(), execution.history().end(),
                                        [&](const v1::ExecutionEvent& e) { return e.kind() == kind; }));
}

class SimulatedCellTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerTest::SetUp();
    if (HasFatalFailure()) return;
    executions_ = v1::ExecutionService::NewStub(server_->channel());
    scenes_ = v1::SceneService::NewStub(server_->channel());
    auto robot = robot::RobotModel::FromUrdfFile(std::string(TANDEM_DATA_DIR) + "/robot/ur5_track.urdf");
    ASSERT_TRUE(robot.ok()) << robot.status();
    robot_ = std::make_unique<robot::RobotModel>(*std::move(robot));
  }

  // A fresh mosaic scene and an execution of its optimized plan (virtual clock unless `clock` says); the
  // scene's separation monitoring as `monitoring` says, its own when unset.
  v1::Execution Start(std::uint64_t seed = 1, const std::string& scene = "mosaic-9",
                      v1::ClockMode clock = v1::CLOCK_MODE_VIRTUAL,
                      std::optional<model::SeparationMonitoring> monitoring = std::nullopt) {
    Import(scene, monitoring);
    v1::StartExecutionResponse response;
    const grpc::Status status = StartMosaicExecution(server_->channel(), seed, clock, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.execution();
  }

  // The shipped scene `scene`, afresh; its separation monitoring as `monitoring` says, its own when unset.
  void Import(const std::string& scene, std::optional<model::SeparationMonitoring> monitoring = std::nullopt) {
    auto stored = ValueOf(convert::ReadSceneFile(std::string(TANDEM_DATA_DIR) + "/scenes/" + scene + ".json"), scene);
    if (monitoring) stored.separation_monitoring = *monitoring;
    grpc::ClientContext context;
    v1::ImportSceneRequest request;
    *request.mutable_scene() = convert::ToProto(stored);
    v1::ImportSceneResponse imported_scene;
    const grpc::Status imported = scenes_->ImportScene(&context, request, &imported_scene);
    EXPECT_TRUE(imported.ok()) << imported.error_message();
  }

  cell::CellReport Run(cell::CellOptions options) {
    auto report = cell::RunSimulatedCell(server_->channel(), *robot_, options);
    EXPECT_TRUE(report.ok()) << report.status() << "\n" << server_->Log();
    return report.ok() ? *report : cell::CellReport{};
  }

  v1::Scene Scene() {
    v1::GetSceneRequest request;
    v1::GetSceneResponse response;
    EXPECT_TRUE(scenes_->GetScene(CallContext(kCallS).get(), request, &response).ok());
    return response.scene();
  }

  // Every slot holds exactly one cube, of the colour it requires, and every cube is in one slot at most.
  void ExpectEverySlotFilledOnceWithTheRightColour() {
    const v1::Scene scene = Scene();
    std::map<std::string, int> cubes_in_slot;
    for (const v1::Object& object : scene.objects()) {
      if (object.state() != v1::OBJECT_STATE_PLACED) continue;
      ++cubes_in_slot[object.slot_label()];
      const auto slot = std::find_if(scene.slots().begin(), scene.slots().end(),
                                     [&](const v1::Slot& s) { return s.label() == object.slot_label(); });
      ASSERT_NE(slot, scene.slots().end()) << object.id() << " is placed in unknown slot " << object.slot_label();
      EXPECT_EQ(object.tags().at("color"), slot->required_tags().at("color")) << object.id() << " in " << slot->label();
    }
    for (const v1::Slot& slot : scene.slots()) EXPECT_EQ(cubes_in_slot[slot.label()], 1) << slot.label();
  }

  std::unique_ptr<v1::ExecutionService::Stub> executions_;
  std::unique_ptr<v1::SceneService::Stub> scenes_;
  std::unique_ptr<robot::RobotModel> robot_;
};

TEST_F(SimulatedCellTest, AWholeMosaicRunFillsEverySlotAndItsMetricsAddUp) {
  cell::CellOptions options;
  options.execution_id = Start().id();
  const cell::CellReport report = Run(options);
  const v1::Execution& execution = report.execution;
  ASSERT_EQ(execution.state(), v1::EXECUTION_STATE_SUCCEEDED) << execution.failure();
  ExpectEverySlotFilledOnceWithTheRightColour();
  for (const v1::TaskProgress& task : execution.tasks()) {
    EXPECT_EQ(task.status(), v1::TASK_STATUS_DONE) << task.task_id();
    EXPECT_LE(task.actual_start_s(), task.actual_end_s()) << task.task_id();
  }
  // The paper's definitions, from the workers' own times.
  const v1::ExecutionMetrics& m = execution.metrics();
  double robot_end = 0, human_end = 0;
  for (const v1::TaskProgress& task : execution.tasks()) {
    (task.worker_id() == "robot" ? robot_end : human_end) =
        std::max(task.worker_id() == "robot" ? robot_end : human_end, task.actual_end_s());
  }
  EXPECT_NEAR(m.robot_time_s(), robot_end, 1e-6);
  EXPECT_NEAR(m.human_time_s(), human_end, 1e-6);
  EXPECT_NEAR(m.process_time_s(), std::max(robot_end, human_end), 1e-6);
  EXPECT_NEAR(m.idle_time_percent(), 100.0 * std::abs(robot_end - human_end) / m.process_time_s(), 1e-6);
  EXPECT_NEAR(m.concurrent_time_percent(),
              100.0 * (std::min(robot_end, human_end) - m.safety_stop_time_s()) / m.process_time_s(), 1e-6);
  EXPECT_NEAR(m.safety_stop_time_s(), report.robot_held_s, 1e-6);
  EXPECT_EQ(m.replans(), Count(execution, v1::EXECUTION_EVENT_KIND_REPLANNED));
  EXPECT_GT(m.robot_distance_rad(), 0.0);
  // The monitoring never let the robot move within the protective distance, and the person's arm stopped
  // short of the robot wherever it stood.
  EXPECT_GT(report.min_distance_moving_m, model::SeparationMonitoring{}.protective_distance_m);
  EXPECT_GT(report.min_distance_m, 0.0);
  // The human published where it stands, and is back home at the end.
  const v1::Scene scene = Scene();
  EXPECT_NEAR(scene.human().pose().position().x(), 0.0, 1e-9);
}

// Worker streams replaced again and again mid-run, every other old one left open and silent: the server
// gives each worker id to its newest stream, sends the dispatches not yet started again, and frees the old
// streams (more are left open than the server's 64 worker streams, so it must), and the run is the one
// the same seed gives without them.
TEST_F(SimulatedCellTest, WorkersThatReconnectAllTheTimeGetTheSameRun) {
  cell::CellOptions options;
  options.execution_id = Start().id();
  const cell::CellReport steady = Run(options);
  ASSERT_EQ(steady.execution.state(), v1::EXECUTION_STATE_SUCCEEDED) << steady.execution.failure();
  options.execution_id = Start().id();
  options.reconnect_every = 3;
  const cell::CellReport reconnecting = Run(options);
  ASSERT_EQ(reconnecting.execution.state(), v1::EXECUTION_STATE_SUCCEEDED) << reconnecting.execution.failure();
  EXPECT_GT(reconnecting.reconnects / 2, 64) << "fewer streams left open than the server's cap";
  ExpectEverySlotFilledOnceWithTheRightColour();
  EXPECT_DOUBLE_EQ(reconnecting.execution.metrics().process_time_s(), steady.execution.metrics().process_time_s());
  EXPECT_EQ(reconnecting.execution.metrics().replans(), steady.execution.metrics().replans());
  ASSERT_EQ(reconnecting.execution.tasks_size(), steady.execution.tasks_size());
  for (int t = 0; t < steady.execution.tasks_size(); ++t) {
    EXPECT_EQ(reconnecting.execution.tasks(t).worker_id(), steady.execution.tasks(t).worker_id()) << t;
  }
}

// The robot is moved along its track (by hand, or a jog) after its first action was planned from where
// the scene had it: the cell refuses a trajectory that does not start where it stands, saying where that
// is, and the server plans the action again from there. The run still fills the mosaic.
TEST_F(SimulatedCellTest, ATrajectoryThatDoesNotStartWhereTheRobotStandsIsRefusedAndPlannedAgainFromThere) {
  cell::CellOptions options;
  options.execution_id = Start().id();
  v1::SetRobotConfigurationRequest moved;
  *moved.mutable_configuration() = Scene().robot();
  ASSERT_EQ(moved.configuration().joint_names(0), "track_joint");
  moved.mutable_configuration()->set_positions(0, moved.configuration().positions(0) + 0.15);
  v1::SetRobotConfigurationResponse set;
  ASSERT_TRUE(scenes_->SetRobotConfiguration(CallContext(kCallS).get(), moved, &set).ok());
  const cell::CellReport report = Run(options);
  EXPECT_EQ(report.misplaced_trajectories, 1);
  ASSERT_EQ(report.execution.state(), v1::EXECUTION_STATE_SUCCEEDED) << report.execution.failure();
  const auto refusal =
      std::find_if(report.execution.history().begin(), report.execution.history().end(),
                   [](const v1::ExecutionEvent& e) { return e.kind() == v1::EXECUTION_EVENT_KIND_REFUSED; });
  ASSERT_NE(refusal, report.execution.history().end());
  EXPECT_THAT(refusal->detail(), HasSubstr("from where the robot stands"));
  ExpectEverySlotFilledOnceWithTheRightColour();
}

// A fresh database: the plan's robot durations are estimated by planning (no calibration run), and the
// robot, playing what it was dispatched under the scene's monitoring beside the human, keeps every bound.
TEST_F(SimulatedCellTest, OnAFreshDatabaseTheRobotKeepsThePlannedBoundsOfEveryTask) {
  for (std::uint64_t seed : {1u, 2u}) {
    cell::CellOptions options;
    options.seed = seed;
    options.execution_id = Start(seed).id();
    const cell::CellReport report = Run(options);
    ASSERT_EQ(report.execution.state(), v1::EXECUTION_STATE_SUCCEEDED) << report.execution.failure();
    int robot_tasks = 0;
    for (const v1::ExecutionEvent& event : report.execution.history()) {
      EXPECT_FALSE(event.kind() == v1::EXECUTION_EVENT_KIND_OVERRUN && event.worker_id() == "robot")
          << "seed " << seed << ": " << event.task_id() << " at " << event.time_s() << " s: " << event.detail();
      robot_tasks += event.kind() == v1::EXECUTION_EVENT_KIND_FINISHED && event.worker_id() == "robot";
    }
    EXPECT_GT(robot_tasks, 0);
  }
}

TEST_F(SimulatedCellTest, MonitoringSlowsAndHoldsTheRobotNearTheHumanAndNeverMovesItTooClose) {
  cell::CellOptions options;
  // A wide monitored zone, the scene's: the shared mosaic is always within it.
  options.execution_id = Start(1, "mosaic-9", v1::CLOCK_MODE_VIRTUAL, model::SeparationMonitoring{0.20, 0.60, 0.1}).id();
  const cell::CellReport report = Run(options);
  ASSERT_EQ(report.execution.state(), v1::EXECUTION_STATE_SUCCEEDED) << report.execution.failure();
  EXPECT_GT(report.robot_slowed_s, 0.0);
  EXPECT_GT(report.robot_held_s, 0.0);
  EXPECT_GT(report.execution.metrics().safety_stop_time_s(), 0.0);
  EXPECT_GT(report.min_distance_moving_m, 0.20);
  // The human came closer than that while the robot stood still: the hold is what kept them apart.
  EXPECT_LT(report.min_distance_m, 0.20);
  ExpectEverySlotFilledOnceWithTheRightColour();
}

TEST_F(SimulatedCellTest, ARefusalAndAMovedCubeAreHandledEndToEnd) {
  const v1::Execution started = Start();
  // The cube the robot's first action picks, moved away before the gripper closes on it.
  std::string picked;
  for (const v1::TaskProgress& task : started.tasks()) {
    if (task.worker_id() == "robot" && task.status() == v1::TASK_STATUS_DISPATCHED) picked = task.object_id();
  }
  ASSERT_FALSE(picked.empty()) << "no robot action dispatched at the start";
  cell::CellOptions options;
  options.execution_id = started.id();
  options.refusal_probability = 0.3;
  options.max_refusals_per_task = 2;  // below the executive's give-backs of a human-only task
  options.seed = 2;
  options.perturbations.push_back({cell::ScenePerturbation::Kind::kMoveCube, picked, 0.5, {0.6, 0.75, 0.775}});
  const cell::CellReport report = Run(options);
  const v1::Execution& execution = report.execution;
  ASSERT_EQ(execution.state(), v1::EXECUTION_STATE_SUCCEEDED) << execution.failure();
  ExpectEverySlotFilledOnceWithTheRightColour();
  // The server saw the cube move under the robot's action before the gripper closed: withdrawn, retraced,
  // dispatched again; no grasp of empty air.
  EXPECT_EQ(report.withdrawn_tasks, 1);
  EXPECT_EQ(report.grasp_failures, 0);
  const bool withdrawn = std::any_of(execution.history().begin(), execution.history().end(), [&](const v1::ExecutionEvent& e) {
    return e.kind() == v1::EXECUTION_EVENT_KIND_WITHDRAWN && e.detail().find(picked) != std::string::npos;
  });
  EXPECT_TRUE(withdrawn) << "no WITHDRAWN event names " << picked;
  EXPECT_GT(report.refusals, 0);
  int human_refusals = 0;
  for (const v1::ExecutionEvent& e : execution.history()) {
    if (e.kind() == v1::EXECUTION_EVENT_KIND_REFUSED && e.worker_id() == "human") ++human_refusals;
  }
  EXPECT_EQ(human_refusals, report.refusals);
  EXPECT_GE(execution.metrics().replans(), report.refusals + 1);
}

TEST_F(SimulatedCellTest, TheVirtualClockGivesTheSameRunForTheSameSeed) {
  std::vector<v1::Execution> runs;
  for (int i = 0; i < 2; ++i) {
    cell::CellOptions options;
    options.execution_id = Start(3).id();
    options.seed = 5;
    options.human_delta_s = 2.0;
    runs.push_back(Run(options).execution);
    ASSERT_EQ(runs.back().state(), v1::EXECUTION_STATE_SUCCEEDED) << runs.back().failure();
  }
  ASSERT_EQ(runs[0].tasks_size(), runs[1].tasks_size());
  for (int i = 0; i < runs[0].tasks_size(); ++i) {
    const v1::TaskProgress& a = runs[0].tasks(i);
    const v1::TaskProgress& b = runs[1].tasks(i);
    EXPECT_EQ(a.worker_id(), b.worker_id()) << a.task_id();
    EXPECT_EQ(a.object_id(), b.object_id()) << a.task_id();
    EXPECT_DOUBLE_EQ(a.actual_start_s(), b.actual_start_s()) << a.task_id();
    EXPECT_DOUBLE_EQ(a.actual_end_s(), b.actual_end_s()) << a.task_id();
  }
  EXPECT_DOUBLE_EQ(runs[0].metrics().process_time_s(), runs[1].metrics().process_time_s());
  EXPECT_DOUBLE_EQ(runs[0].metrics().robot_distance_rad(), runs[1].metrics().robot_distance_rad());
}

// The two sides of an experiment run one seed: a human task both give the human takes the same time in
// both, however differently their plans order and allocate the tasks.
TEST_F(SimulatedCellTest, OneSeedGivesAHumanTaskTheSameDurationWhicheverPlanDispatchesIt) {
  std::vector<v1::Execution> runs;
  for (const v1::ProcessStrategy strategy : {v1::PROCESS_STRATEGY_OPTIMIZED, v1::PROCESS_STRATEGY_FEASIBLE}) {
    Import("mosaic-9");
    v1::StartExecutionRequest request;
    request.mutable_mosaic();
    request.set_clock(v1::CLOCK_MODE_VIRTUAL);
    request.set_process_strategy(strategy);
    request.set_seed(2);
    v1::StartExecutionResponse started;
    const grpc::Status status = executions_->StartExecution(CallContext(kCallS).get(), request, &started);
    ASSERT_TRUE(status.ok()) << status.error_message();
    cell::CellOptions options;
    options.execution_id = started.execution().id();
    options.seed = 7;
    options.human_delta_s = 1.0;
    runs.push_back(Run(options).execution);
    ASSERT_EQ(runs.back().state(), v1::EXECUTION_STATE_SUCCEEDED) << runs.back().failure();
  }
  std::map<std::string, const v1::TaskProgress*> first;
  for (const v1::TaskProgress& task : runs[0].tasks()) first[task.task_id()] = &task;
  int both_human = 0, started_elsewhen = 0;
  for (const v1::TaskProgress& task : runs[1].tasks()) {
    const v1::TaskProgress& other = *first.at(task.task_id());
    if (task.worker_id() != "human" || other.worker_id() != "human") continue;
    ++both_human;
    started_elsewhen += std::abs(task.actual_start_s() - other.actual_start_s()) > 1e-6;
    EXPECT_NEAR(task.actual_end_s() - task.actual_start_s(), other.actual_end_s() - other.actual_start_s(), 1e-6)
        << task.task_id();
  }
  EXPECT_GE(both_human, 2) << "the two plans share too few human tasks to compare";
  EXPECT_GT(started_elsewhen, 0) << "the two plans dispatched the human's shared tasks at the same times";
}

TEST_F(SimulatedCellTest, OnTheRealClockAMosaicTakesItsOwnTime) {
  // The server's clock of the execution starts inside StartExecution; the cell joins after it, later still
  // on a slow (e.g. sanitized) build. The wall time to compare is therefore the test's, from before the start.
  const auto before_start = std::chrono::steady_clock::now();
  cell::CellOptions options;
  options.execution_id = Start(1, "mosaic-4", v1::CLOCK_MODE_REAL).id();
  options.real_time = true;
  const cell::CellReport report = Run(options);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - before_start).count();
  ASSERT_EQ(report.execution.state(), v1::EXECUTION_STATE_SUCCEEDED) << report.execution.failure();
  ExpectEverySlotFilledOnceWithTheRightColour();
  EXPECT_GE(wall_s, 0.95 * report.execution.metrics().process_time_s());
}

// --robot-only: the cell is the robot alone; a person (here the test, on the human's stream) does the
// human's tasks. On the real clock the robot publishes where it stands while it moves.
TEST_F(SimulatedCellTest, RobotOnlyLeavesTheHumansTasksToAPersonAndPublishesWhereTheRobotStands) {
  const v1::Execution started = Start(2, "mosaic-4", v1::CLOCK_MODE_REAL);
  auto scenes = v1::SceneService::NewStub(server_->channel());
  grpc::ClientContext watch_context;
  auto watch = scenes->WatchScene(&watch_context, {});
  std::atomic<int> robot_moves{0};
  std::thread watcher([&] {
    v1::WatchSceneResponse change;
    while (watch->Read(&change)) {
      if (change.kind() == v1::SCENE_CHANGE_KIND_ROBOT_MOVED) ++robot_moves;
    }
  });
  const auto origin = std::chrono::steady_clock::now();
  const double origin_s = started.now_s();
  const auto now_s = [&] { return origin_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - origin).count(); };
  auto executions = v1::ExecutionService::NewStub(server_->channel());
  int human_tasks = 0;
  std::thread person([&] {
    Worker human(*executions, started.id(), "human");
    while (auto dispatch = human.NextDispatch()) {
      if (dispatch->stop()) break;
      ASSERT_FALSE(dispatch->object_choices().empty()) << dispatch->task_id();
      human.Send(v1::TASK_EVENT_KIND_STARTED, dispatch->task_id(), now_s());
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      human.Send(v1::TASK_EVENT_KIND_FINISHED, dispatch->task_id(), now_s(), dispatch->object_choices(0));
      ++human_tasks;
    }
    human.Close();
  });
  cell::CellOptions options;
  options.execution_id = started.id();
  options.robot_only = true;
  options.real_time = true;
  const cell::CellReport report = Run(options);
  person.join();
  watch_context.TryCancel();
  watcher.join();
  ASSERT_EQ(report.execution.state(), v1::EXECUTION_STATE_SUCCEEDED) << report.execution.failure();
  ExpectEverySlotFilledOnceWithTheRightColour();
  EXPECT_EQ(report.human_tasks, 0) << "the cell played no human";
  EXPECT_GT(human_tasks, 0);
  EXPECT_EQ(report.robot_tasks + human_tasks, 4);
  // Several configurations per robot task while it moved (10 Hz), beside the one recorded at each end.
  EXPECT_GT(robot_moves.load(), 2 * report.robot_tasks);
}

TEST_F(SimulatedCellTest, BadOptionsAndAWrongClockAreRefusedNamingWhy) {
  cell::CellOptions options;
  options.execution_id = Start().id();
  options.step_s = 0.0;
  auto bad = cell::RunSimulatedCell(server_->channel(), *robot_, options);
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("step_s: 0"));
  options.step_s = cell::CellOptions{}.step_s;
  options.real_time = true;
  auto wrong_clock = cell::RunSimulatedCell(server_->channel(), *robot_, options);
  ASSERT_FALSE(wrong_clock.ok());
  EXPECT_EQ(wrong_clock.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(wrong_clock.status().message()), HasSubstr("CLOCK_MODE_VIRTUAL"));
  options.real_time = false;
  options.robot_only = true;
  auto robot_only_virtual = cell::RunSimulatedCell(server_->channel(), *robot_, options);
  ASSERT_FALSE(robot_only_virtual.ok());
  EXPECT_THAT(std::string(robot_only_virtual.status().message()), HasSubstr("robot_only: a person"));
}

}  // namespace
}  // namespace tandem::testing
