// PlanProcess over real gRPC: plans of the stored mosaic pass the independent plan checker, bad models
// get FAILED_PRECONDITION / INVALID_ARGUMENT naming the task, cycle or field, and deadlines are honoured.
// EstimateDurations: progress, then an estimate whose bounds hold its samples, kept until the scene's
// content changes; the mosaic's plan says where its durations came from.

#include <gmock/gmock.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/common/str_cat.h"
#include "core/process/model_families.h"
#include "core/process/plan_checker.h"
#include "proto/convert/process_convert.h"
#include "tandem/v1/planner.grpc.pb.h"
#include "tandem/v1/scene.grpc.pb.h"
#include "tests/integration/loopback_http.h"
#include "tests/integration/server_process.h"

namespace tandem::testing {
namespace {

using ::testing::HasSubstr;

// Calls of this suite get 20 s unless they say otherwise.
constexpr double kCallS = 20;

class PlannerServiceTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerTest::SetUp();
    if (HasFatalFailure()) return;
    planner_ = v1::PlannerService::NewStub(server_->channel());
  }

  void Import(const std::string& file) { ASSERT_TRUE(ImportDataScene(server_->channel(), file).ok()); }

  grpc::Status Plan(const v1::PlanProcessRequest& request, v1::PlanProcessResponse* response, double seconds = 20) {
    return planner_->PlanProcess(CallContext(seconds).get(), request, response);
  }

  // One EstimateDurations call to its end: what it streamed.
  struct Estimated {
    grpc::Status status;
    std::vector<v1::EstimateDurationsProgress> progress;
    std::optional<v1::EstimateDurationsResponse> last;  // the message with the estimate
    int after_last = 0;                                 // messages after it (none should come)
  };
  Estimated Estimate(bool recompute) {
    v1::EstimateDurationsRequest request;
    request.set_recompute(recompute);
    Estimated estimated;
    auto context = CallContext(120);
    auto reader = planner_->EstimateDurations(context.get(), request);
    v1::EstimateDurationsResponse update;
    while (reader->Read(&update)) {
      if (estimated.last) {
        ++estimated.after_last;
      } else if (update.has_progress()) {
        estimated.progress.push_back(update.progress());
      } else if (update.has_estimate()) {
        estimated.last = update;
      }
    }
    estimated.status = reader->Finish();
    return estimated;
  }

  std::unique_ptr<v1::PlannerService::Stub> planner_;
};

// A small model: the robot may do A, the human B, either C; A before B.
v1::ProcessModel SmallModel() {
  v1::ProcessModel model;
  model.set_name("small");
  auto* robot = model.add_workers();
  robot->set_id("robot");
  robot->set_kind(v1::WORKER_KIND_ROBOT);
  auto* human = model.add_workers();
  human->set_id("human");
  human->set_kind(v1::WORKER_KIND_HUMAN);
  auto add_task = [&](const std::string& id, const std::vector<std::pair<std::string, double>>& durations) {
    auto* task = model.add_tasks();
    task->set_id(id);
    for (const auto& [worker, nominal] : durations) {
      auto* d = task->add_durations();
      d->set_worker_id(worker);
      d->set_nominal_s(nominal);
      d->set_delta_s(nominal * 0.1);
    }
  };
  add_task("A", {{"robot", 10}});
  add_task("B", {{"human", 8}});
  add_task("C", {{"robot", 6}, {"human", 9}});
  auto* target = model.add_targets();
  target->set_id("T");
  for (const char* task : {"A", "B", "C"}) target->add_task_ids(task);
  auto* precedence = model.add_precedences();
  precedence->set_before("A");
  precedence->set_after("B");
  return model;
}

TEST_F(PlannerServiceTest, PlansTheStoredMosaicAndThePlanPassesTheChecker) {
  Import("scenes/mosaic-16.json");
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"  // the deprecated strategy is still served
  const v1::ProcessStrategy deprecated_movement_level = v1::PROCESS_STRATEGY_MOVEMENT_LEVEL;
#pragma GCC diagnostic pop
  const std::pair<v1::ProcessStrategy, v1::MosaicLevel> cases[] = {
      {v1::PROCESS_STRATEGY_OPTIMIZED, v1::MOSAIC_LEVEL_TASK},      {v1::PROCESS_STRATEGY_HR_BALANCING, v1::MOSAIC_LEVEL_UNSPECIFIED},
      {v1::PROCESS_STRATEGY_FEASIBLE, v1::MOSAIC_LEVEL_TASK},       {v1::PROCESS_STRATEGY_FIXED_DURATION, v1::MOSAIC_LEVEL_TASK},
      {v1::PROCESS_STRATEGY_OPTIMIZED, v1::MOSAIC_LEVEL_MOVEMENT}, {deprecated_movement_level, v1::MOSAIC_LEVEL_UNSPECIFIED}};
  for (const auto& [strategy, level] : cases) {
    SCOPED_TRACE(v1::ProcessStrategy_Name(strategy) + " " + v1::MosaicLevel_Name(level));
    v1::PlanProcessRequest request;
    request.mutable_mosaic()->set_level(level);
    request.set_strategy(strategy);
    // The budget includes building the model (the movement level times 187 movements): room for a slow,
    // e.g. sanitized, build; the gap ends the search early where it can.
    request.set_time_budget_s(3.0);
    request.set_stop_gap(0.05);
    request.set_seed(3);
    request.set_return_model(true);
    v1::PlanProcessResponse response;
    // On a fresh database the robot's durations are estimated before the search: room for a sanitized build.
    const grpc::Status status = Plan(request, &response, 120);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(response.model().tasks_size(), 16);
    EXPECT_GE(response.plan().objectives().makespan_s(), response.lower_bound_s() - 1e-9);
    EXPECT_GT(response.statistics().nodes_expanded(), 0);
    auto model = convert::FromProto(response.model());
    ASSERT_TRUE(model.ok());
    model::ProcessPlan plan;
    plan.makespan_s = response.plan().objectives().makespan_s();
    for (const auto& timeline : response.plan().timelines()) {
      model::PlannedTimeline t{timeline.state_variable(), timeline.worker_id(), {}};
      for (const auto& token : timeline.tokens()) {
        model::PlannedToken k;
        k.value = token.value();
        k.start = {token.start().lower_s(), token.start().upper_s()};
        k.end = {token.end().lower_s(), token.end().upper_s()};
        t.tokens.push_back(k);
      }
      plan.timelines.push_back(t);
    }
    const bool fixed = strategy == v1::PROCESS_STRATEGY_FIXED_DURATION;
    EXPECT_TRUE(process::CheckPlan(*model, plan, fixed).ok()) << process::CheckPlan(*model, plan, fixed);
  }
}

// The ids of `model`'s tasks that a robot worker may do.
std::set<std::string> RobotCapableTasks(const v1::ProcessModel& model) {
  std::set<std::string> robots;
  for (const auto& worker : model.workers()) {
    if (worker.kind() == v1::WORKER_KIND_ROBOT) robots.insert(worker.id());
  }
  std::set<std::string> tasks;
  for (const auto& task : model.tasks()) {
    for (const auto& duration : task.durations()) {
      if (robots.count(duration.worker_id())) tasks.insert(task.id());
    }
  }
  return tasks;
}

TEST_F(PlannerServiceTest, EstimateDurationsStreamsProgressThenAnEstimateKeptUntilTheSceneChanges) {
  Import("scenes/mosaic-9.json");
  v1::PlanProcessRequest plan;
  plan.mutable_mosaic()->set_durations_source(v1::DURATIONS_SOURCE_GEOMETRIC);
  plan.set_time_budget_s(0.5);
  plan.set_return_model(true);
  v1::PlanProcessResponse geometric;
  const grpc::Status planned_geometric = Plan(plan, &geometric);
  ASSERT_TRUE(planned_geometric.ok()) << planned_geometric.error_message();
  EXPECT_EQ(geometric.durations_source(), v1::DURATIONS_SOURCE_GEOMETRIC);
  const std::set<std::string> robot_tasks = RobotCapableTasks(geometric.model());
  ASSERT_FALSE(robot_tasks.empty());

  // Computed: one progress message per robot task, tasks_done rising to tasks_total, then the estimate.
  const Estimated first = Estimate(false);
  ASSERT_TRUE(first.status.ok()) << first.status.error_message();
  ASSERT_TRUE(first.last.has_value());
  EXPECT_FALSE(first.last->kept());
  EXPECT_EQ(first.after_last, 0);
  ASSERT_EQ(first.progress.size(), robot_tasks.size());
  std::set<std::string> progressed;
  for (size_t i = 0; i < first.progress.size(); ++i) {
    EXPECT_EQ(first.progress[i].tasks_done(), static_cast<int>(i) + 1);
    EXPECT_EQ(first.progress[i].tasks_total(), static_cast<int>(robot_tasks.size()));
    progressed.insert(first.progress[i].task_id());
  }
  EXPECT_EQ(progressed, robot_tasks);
  const v1::DurationEstimate& estimate = first.last->estimate();
  EXPECT_EQ(estimate.unplannable_task_ids_size(), 0);
  std::set<std::string> estimated;
  for (const auto& task : estimate.robot_tasks()) {
    SCOPED_TRACE(task.task_id());
    estimated.insert(task.task_id());
    ASSERT_GT(task.samples_s_size(), 0);
    const auto [fastest, slowest] = std::minmax_element(task.samples_s().begin(), task.samples_s().end());
    EXPECT_LE(task.nominal_s() - task.delta_s(), *fastest + 1e-9);
    EXPECT_GE(task.nominal_s() + task.delta_s(), *slowest - 1e-9);
  }
  EXPECT_EQ(estimated, robot_tasks);
  EXPECT_EQ(estimate.robot_tasks_size(), static_cast<int>(robot_tasks.size()));
  EXPECT_GT(estimate.actions_planned(), 0);
  EXPECT_GT(estimate.scene_version(), 0);

  // Asked again: the same estimate, kept, without progress and without planning anything.
  const Estimated second = Estimate(false);
  ASSERT_TRUE(second.status.ok()) << second.status.error_message();
  ASSERT_TRUE(second.last.has_value());
  EXPECT_TRUE(second.last->kept());
  EXPECT_TRUE(second.progress.empty());
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(second.last->estimate(), estimate))
      << second.last->estimate().DebugString() << "\nvs\n" << estimate.DebugString();

  // The mosaic's plan takes its robot durations from that estimate unless told otherwise.
  plan.mutable_mosaic()->clear_durations_source();
  v1::PlanProcessResponse planned;
  const grpc::Status planned_status = Plan(plan, &planned);
  ASSERT_TRUE(planned_status.ok()) << planned_status.error_message();
  EXPECT_EQ(planned.durations_source(), v1::DURATIONS_SOURCE_PLANNED);

  const Estimated recomputed = Estimate(true);
  ASSERT_TRUE(recomputed.status.ok()) << recomputed.status.error_message();
  ASSERT_TRUE(recomputed.last.has_value());
  EXPECT_FALSE(recomputed.last->kept());
  EXPECT_EQ(recomputed.progress.size(), robot_tasks.size());

  // A free cube moved: the scene's content is another, and so is its estimate.
  auto scenes = v1::SceneService::NewStub(server_->channel());
  v1::UpdateObjectRequest move;
  move.mutable_object()->set_id("cube-blue-02");
  auto* position = move.mutable_object()->mutable_pose()->mutable_position();
  position->set_x(0.4);
  position->set_y(0.37);
  position->set_z(0.775);
  move.mutable_object()->mutable_pose()->mutable_orientation()->set_w(1.0);
  move.mutable_update_mask()->add_paths("pose");
  v1::UpdateObjectResponse moved;
  const grpc::Status move_status = scenes->UpdateObject(CallContext(kCallS).get(), move, &moved);
  ASSERT_TRUE(move_status.ok()) << move_status.error_message();
  const Estimated stale = Estimate(false);
  ASSERT_TRUE(stale.status.ok()) << stale.status.error_message();
  ASSERT_TRUE(stale.last.has_value());
  EXPECT_FALSE(stale.last->kept());
  EXPECT_EQ(stale.last->estimate().scene_version(), moved.version());
  EXPECT_NE(stale.last->estimate().scene_digest(), estimate.scene_digest());
}

TEST_F(PlannerServiceTest, EstimateDurationsNeedsAMosaicAndHonoursTheDeadline) {
  v1::EstimateDurationsResponse update;
  auto empty_context = CallContext(kCallS);
  auto reader = planner_->EstimateDurations(empty_context.get(), {});
  while (reader->Read(&update)) {
  }
  const grpc::Status empty = reader->Finish();  // nothing imported yet
  EXPECT_EQ(empty.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << empty.error_message();
  EXPECT_THAT(empty.error_message(), HasSubstr("no slots"));

  // Mosaic-50's estimate takes seconds: a call with half a second gets no estimate. (That the estimator
  // stops at the deadline is its own test's, EstimatorTest, where the polls can be counted.)
  Import("scenes/mosaic-50.json");
  auto context = CallContext(0.5);
  auto short_call = planner_->EstimateDurations(context.get(), {});
  bool estimate_came = false;
  while (short_call->Read(&update)) estimate_came = estimate_came || update.has_estimate();
  const grpc::Status status = short_call->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  EXPECT_FALSE(estimate_came);
}

// The model is echoed only to a caller that asks for it: as given for an inline model, as built for a
// mosaic goal.
TEST_F(PlannerServiceTest, TheModelPlannedIsReturnedOnlyWhenAskedFor) {
  Import("scenes/mosaic-4.json");
  v1::PlanProcessRequest inline_model;
  *inline_model.mutable_model() = SmallModel();
  v1::PlanProcessRequest mosaic;
  mosaic.mutable_mosaic();
  mosaic.set_time_budget_s(1.0);
  for (v1::PlanProcessRequest* request : {&inline_model, &mosaic}) {
    SCOPED_TRACE(request->has_mosaic() ? "mosaic goal" : "inline model");
    v1::PlanProcessResponse without;
    const grpc::Status planned = Plan(*request, &without, 120);
    ASSERT_TRUE(planned.ok()) << planned.error_message();
    EXPECT_FALSE(without.has_model());
    EXPECT_GT(without.plan().timelines_size(), 0);

    request->set_return_model(true);
    v1::PlanProcessResponse with;
    const grpc::Status echoed = Plan(*request, &with, 120);
    ASSERT_TRUE(echoed.ok()) << echoed.error_message();
    ASSERT_TRUE(with.has_model());
    if (request->has_model()) {
      EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(with.model(), request->model()));
    } else {
      EXPECT_EQ(with.model().tasks_size(), 4);
    }
  }
}

TEST_F(PlannerServiceTest, InlineModelRespectsPrecedence) {
  v1::PlanProcessRequest request;
  *request.mutable_model() = SmallModel();
  v1::PlanProcessResponse response;
  const grpc::Status status = Plan(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  double a_end = -1;
  double b_start = -1;
  for (const auto& timeline : response.plan().timelines()) {
    for (const auto& token : timeline.tokens()) {
      if (timeline.worker_id().empty()) continue;
      if (token.value() == "A") a_end = token.expected_end_s();
      if (token.value() == "B") b_start = token.expected_start_s();
    }
  }
  EXPECT_GE(b_start, a_end - 1e-9);
  // B waits for A (10 s) and takes 8 s, so nothing beats 18 s; both allocations of C reach it.
  EXPECT_NEAR(response.plan().objectives().makespan_s(), 18.0, 1e-6);
  EXPECT_NEAR(response.lower_bound_s(), 18.0, 1e-6);
  EXPECT_TRUE(response.statistics().search_complete());
}

TEST_F(PlannerServiceTest, InfeasibleModelsNameTheirCause) {
  struct Case {
    std::string name;
    std::function<void(v1::ProcessModel&)> edit;
    grpc::StatusCode code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"task without worker", [](v1::ProcessModel& m) { m.mutable_tasks(1)->clear_durations(); },
       grpc::StatusCode::FAILED_PRECONDITION, "task \"B\" has no worker"},
      {"precedence cycle",
       [](v1::ProcessModel& m) {
         auto* p = m.add_precedences();
         p->set_before("B");
         p->set_after("A");
       },
       grpc::StatusCode::FAILED_PRECONDITION, "precedence cycle: "},
      {"horizon below the bound", [](v1::ProcessModel& m) { m.set_max_process_time_s(5); },
       grpc::StatusCode::FAILED_PRECONDITION, "max_process_time_s 5 is below the makespan lower bound"},
      {"unknown worker", [](v1::ProcessModel& m) { m.mutable_tasks(2)->mutable_durations(0)->set_worker_id("ghost"); },
       grpc::StatusCode::INVALID_ARGUMENT, "tasks[2].durations[0].worker_id: \"ghost\""},
      {"unknown worker kind", [](v1::ProcessModel& m) { m.mutable_workers(0)->set_kind(static_cast<v1::WorkerKind>(9)); },
       grpc::StatusCode::INVALID_ARGUMENT, "workers[0].kind: unknown enum value 9"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    v1::PlanProcessRequest request;
    *request.mutable_model() = SmallModel();
    c.edit(*request.mutable_model());
    v1::PlanProcessResponse response;
    const grpc::Status status = Plan(request, &response);
    EXPECT_EQ(status.error_code(), c.code) << status.error_message();
    EXPECT_THAT(status.error_message(), HasSubstr(c.message));
  }
}

TEST_F(PlannerServiceTest, BadRequestsAreNamed) {
  v1::PlanProcessRequest request;
  v1::PlanProcessResponse response;
  EXPECT_THAT(Plan(request, &response).error_message(), HasSubstr("model_source"));
  request.set_model_json("{\"workers\": [{\"idd\": \"x\"}]}");
  grpc::Status status = Plan(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("model_json"));
  *request.mutable_model() = SmallModel();
  request.set_time_budget_s(-1);
  EXPECT_THAT(Plan(request, &response).error_message(), HasSubstr("time_budget_s: -1"));
  request.set_time_budget_s(0);
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"  // the deprecated strategy asks for the mosaic
  request.set_strategy(v1::PROCESS_STRATEGY_MOVEMENT_LEVEL);
#pragma GCC diagnostic pop
  status = Plan(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("use the mosaic goal with level MOSAIC_LEVEL_MOVEMENT"));
  request.set_strategy(v1::PROCESS_STRATEGY_OPTIMIZED);
  request.mutable_mosaic()->set_level(static_cast<v1::MosaicLevel>(9));
  status = Plan(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("mosaic.level: unknown enum value 9"));
  *request.mutable_model() = SmallModel();
  v1::PlanProcessRequest mosaic;
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"  // the deprecated field is refused, by name
  mosaic.mutable_mosaic()->set_use_action_planner_durations(true);
  status = Plan(mosaic, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("mosaic.use_action_planner_durations: deprecated"));
  mosaic.mutable_mosaic()->set_use_action_planner_durations(false);
#pragma GCC diagnostic pop
  status = Plan(mosaic, &response);  // nothing imported yet
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(status.error_message(), HasSubstr("no slots"));
}

// A server of its own with the given planning limits and mosaic-50 stored.
std::unique_ptr<ServerProcess> LimitedServer(const TemporaryDirectory& directory, std::vector<std::string> flags) {
  flags.insert(flags.end(), {"--metrics-listen", "127.0.0.1:0", "--metrics-port-file",
                             (directory.path() / "metrics.port").string()});
  auto server = ServerProcess::Start(directory.path() / "limited.db", directory.path() / "limited.log", flags);
  if (server) {
    EXPECT_TRUE(ImportDataScene(server->channel(), "scenes/mosaic-50.json").ok());
  }
  return server;
}

// Whether `running` calls come to hold a planning turn on the server of `directory` (its
// tandem_plans_running gauge) within a minute: a test's next call then finds the turns taken, however long
// this machine took to build the first call's model.
bool PlansRunning(const TemporaryDirectory& directory, int running) {
  const int port = ReadPort(directory.path() / "metrics.port");
  const std::string gauge = StrCat("\ntandem_plans_running ", running, "\n");
  for (int i = 0; i < 600; ++i) {
    if (HttpGet(port, "/metrics").find(gauge) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

// A model no search proves optimal within seconds (100 tasks in rows on two robots and two humans), so
// that the budget decides when the call ends; mosaic-50 is proven optimal in milliseconds.
v1::PlanProcessRequest FullBudgetHardModel(double budget_s) {
  process::CellFamilyOptions cell;
  cell.tasks = 100;
  v1::PlanProcessRequest request;
  *request.mutable_model() = convert::ToProto(process::GenerateCellModel(cell));
  request.set_time_budget_s(budget_s);
  request.set_stop_gap(0.0);
  return request;
}

TEST(PlanningLimits, ACallPastTheConcurrencyCapAndItsQueueIsRefusedNamingTheCap) {
  TemporaryDirectory directory;
  auto server = LimitedServer(directory, {"--max-concurrent-plans", "1", "--max-queued-plans", "0"});
  ASSERT_NE(server, nullptr);
  auto planner = v1::PlannerService::NewStub(server->channel());
  grpc::Status first_status;
  std::thread first([&] {
    v1::PlanProcessResponse response;
    first_status = planner->PlanProcess(CallContext(60).get(), FullBudgetHardModel(6.0), &response);
  });
  ASSERT_TRUE(PlansRunning(directory, 1)) << server->Log();
  v1::PlanProcessResponse refused;
  const grpc::Status second = planner->PlanProcess(CallContext(60).get(), FullBudgetHardModel(1.0), &refused);
  first.join();
  EXPECT_TRUE(first_status.ok()) << first_status.error_message();
  EXPECT_EQ(second.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << second.error_message();
  EXPECT_THAT(second.error_message(), HasSubstr("--max-concurrent-plans 1"));
  // Its turn released, the next call plans (a budget that leaves room for building the model on a slow,
  // e.g. sanitized, build).
  v1::PlanProcessResponse after;
  const grpc::Status third = planner->PlanProcess(CallContext(60).get(), FullBudgetHardModel(3.0), &after);
  EXPECT_TRUE(third.ok()) << third.error_message();
}

// The shipped pod (deploy/kubernetes/tandem.yaml: 2 GiB, no --max-concurrent-plans) runs on the default:
// two calls plan at once (each may take ~450 MB at the synergy cap), whatever the node's core count.
// With no queue, of three calls at once one is refused naming that default; the other two are cancelled.
TEST(PlanningLimits, TwoCallsPlanAtOnceByDefault) {
  TemporaryDirectory directory;
  auto server = LimitedServer(directory, {"--max-queued-plans", "0"});
  ASSERT_NE(server, nullptr);
  auto planner = v1::PlannerService::NewStub(server->channel());
  constexpr int kCalls = 3;
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  for (int i = 0; i < kCalls; ++i) contexts.push_back(CallContext(120));
  std::vector<grpc::Status> statuses(kCalls);
  std::mutex mutex;
  std::vector<std::thread> calls;
  for (int i = 0; i < kCalls; ++i) {
    calls.emplace_back([&, i] {
      v1::PlanProcessResponse response;
      const grpc::Status status = planner->PlanProcess(contexts[i].get(), FullBudgetHardModel(60.0), &response);
      std::lock_guard lock(mutex);
      statuses[i] = status;
      // Refused: the others have their turns, and need not plan on.
      if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
        for (int j = 0; j < kCalls; ++j) {
          if (j != i) contexts[j]->TryCancel();
        }
      }
    });
  }
  for (auto& call : calls) call.join();
  int refused = 0;
  for (const grpc::Status& status : statuses) {
    if (status.error_code() != grpc::StatusCode::RESOURCE_EXHAUSTED) {
      EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
      continue;
    }
    ++refused;
    EXPECT_THAT(status.error_message(), HasSubstr("--max-concurrent-plans 2"));
  }
  EXPECT_EQ(refused, 1);
}

// A queued call whose budget runs out while it waits for a turn is told RESOURCE_EXHAUSTED, not
// DEADLINE_EXCEEDED: its caller's deadline is far away, and a larger budget (or a later call) would do.
TEST(PlanningLimits, ABudgetUsedUpInTheQueueIsToldApartFromTheCallersDeadline) {
  TemporaryDirectory directory;
  auto server = LimitedServer(directory, {"--max-concurrent-plans", "1", "--max-queued-plans", "1"});
  ASSERT_NE(server, nullptr);
  auto planner = v1::PlannerService::NewStub(server->channel());
  auto first_context = CallContext(120);
  std::thread first([&] {
    v1::PlanProcessResponse response;
    planner->PlanProcess(first_context.get(), FullBudgetHardModel(60.0), &response);
  });
  ASSERT_TRUE(PlansRunning(directory, 1)) << server->Log();
  v1::PlanProcessResponse queued;
  const grpc::Status budget = planner->PlanProcess(CallContext(60).get(), FullBudgetHardModel(0.5), &queued);
  EXPECT_EQ(budget.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << budget.error_message();
  EXPECT_THAT(budget.error_message(), HasSubstr("planning budget ran out before the call's deadline"));
  // With the caller's own deadline the first to run out, it is DEADLINE_EXCEEDED.
  const grpc::Status deadline = planner->PlanProcess(CallContext(0.5).get(), FullBudgetHardModel(30.0), &queued);
  EXPECT_EQ(deadline.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << deadline.error_message();
  first_context->TryCancel();
  first.join();
}

// The caller's deadline ends the planning on the server, not only the call: the turn it held is free long
// before its budget would have ended it.
TEST(PlanningLimits, TheCallersDeadlineEndsThePlanningAndFreesItsTurn) {
  TemporaryDirectory directory;
  auto server =
      LimitedServer(directory, {"--max-concurrent-plans", "1", "--max-queued-plans", "1", "--plan-queue-wait", "20"});
  ASSERT_NE(server, nullptr);
  auto planner = v1::PlannerService::NewStub(server->channel());
  grpc::Status first_status;
  std::thread first([&] {
    v1::PlanProcessResponse response;
    first_status = planner->PlanProcess(CallContext(5).get(), FullBudgetHardModel(60.0), &response);
  });
  const bool first_planned = PlansRunning(directory, 1);
  first.join();
  ASSERT_TRUE(first_planned) << "the first call never planned before its deadline; log:\n" << server->Log();
  EXPECT_EQ(first_status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << first_status.error_message();
  // Had the first call planned on to its budget, this one would wait out its 20 s in the queue, refused.
  v1::PlanProcessResponse next;
  const grpc::Status after = planner->PlanProcess(CallContext(60).get(), FullBudgetHardModel(1.0), &next);
  EXPECT_TRUE(after.ok()) << after.error_message();
}

TEST(PlanningLimits, NoCallPlansLongerThanTheServersCeiling) {
  TemporaryDirectory directory;
  auto server = LimitedServer(directory, {"--max-plan-seconds", "2"});
  ASSERT_NE(server, nullptr);
  auto planner = v1::PlannerService::NewStub(server->channel());
  // A minute's budget and no deadline of its own: the ceiling ends the call (building the model included),
  // which returns its best plan, or on a build too slow to find one in time, that there was none. Without
  // the ceiling, the server would answer only when the budget ran out.
  constexpr double kBudgetS = 60.0;
  grpc::ClientContext no_deadline;
  v1::PlanProcessResponse response;
  const auto started = std::chrono::steady_clock::now();
  const grpc::Status status = planner->PlanProcess(&no_deadline, FullBudgetHardModel(kBudgetS), &response);
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_LT(elapsed_s, kBudgetS) << "answered when the budget ran out, not at the ceiling";
  if (status.ok()) {
    EXPECT_LT(response.statistics().planning_time_s(), kBudgetS);
    EXPECT_FALSE(response.statistics().search_complete());
  } else {
    // Not the caller's deadline (it had none): the server's ceiling, told apart.
    EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
    EXPECT_THAT(status.error_message(), HasSubstr("planning budget ran out"));
  }
}

}  // namespace
}  // namespace tandem::testing
