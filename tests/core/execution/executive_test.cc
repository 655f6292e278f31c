// The executive on a virtual clock with scripted workers: every task done once by a worker allowed to do
// it, durations inside their bounds absorbed without replanning, a late human replanned around, refusals
// and unplannable robot actions re-allocated (or the execution failed, named), windows that follow the
// observations, metrics that add up (tasks outside their bounds counted), the initial plan kept through a
// replan, bad reports refused without effect, the same run for the same seed.

#include "core/execution/executive.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <thread>

#include "core/process/process_planner.h"
#include "tests/common/value_of.h"

namespace tandem::execution {
namespace {

using ::testing::HasSubstr;

// A mosaic-like cell: one robot, one human; robot-only, human-only and shared tasks in three targets.
model::ProcessModel CellModel() {
  model::ProcessModel m;
  m.name = "cell";
  m.workers = {{"robot", model::WorkerKind::kRobot, {}}, {"human", model::WorkerKind::kHuman, {}}};
  const char* kinds[] = {"robot", "human", "both"};
  for (int t = 0; t < 9; ++t) {
    model::Task task{"task" + std::to_string(t), {}};
    const std::string kind = kinds[t % 3];
    if (kind != "human") task.durations.push_back({"robot", 6.0 + t % 2, 0.5});
    if (kind != "robot") task.durations.push_back({"human", 5.0 + t % 3, 2.0});
    m.tasks.push_back(std::move(task));
  }
  for (int g = 0; g < 3; ++g) {
    model::Target target{"row" + std::to_string(g), {}};
    for (int t = 3 * g; t < 3 * g + 3; ++t) target.task_ids.push_back("task" + std::to_string(t));
    m.targets.push_back(std::move(target));
  }
  m.precedences = {{"row0", "row2", 0.0}};
  return m;
}

// The plan the executive starts from: proven optimal (within the node cap) by `replanning`'s search.
model::ProcessPlan PlanOf(const model::ProcessModel& m, const process::ProcessPlanningOptions& replanning = {}) {
  Termination termination;
  termination.max_iterations = 20000;
  process::ProcessPlanningOptions options;
  options.strategy = replanning.strategy;
  options.fixed_durations = replanning.fixed_durations;
  return ValueOf(process::PlanProcess(m, options, termination), "PlanProcess").plan;
}

// Plans every robot task as a fixed action, except the tasks told to fail.
class ScriptedActionPlanner : public RobotActionPlanner {
 public:
  std::set<std::string> failing;
  std::set<std::string> failing_beside_human;  // only while a human task is under way
  std::map<std::string, std::set<std::string>> blocked_by;  // only while one of these human tasks is
  std::vector<RobotActionRequest> requests;
  std::chrono::milliseconds takes{0};  // wall time each plan takes
  absl::StatusOr<action::ActionPlan> Plan(const RobotActionRequest& request) override {
    requests.push_back(request);
    std::this_thread::sleep_for(takes);
    bool blocked = failing_beside_human.count(request.task_id) && !request.concurrent_human_tasks.empty();
    if (auto blocking = blocked_by.find(request.task_id); blocking != blocked_by.end()) {
      for (const std::string& human : request.concurrent_human_tasks)
        blocked = blocked || blocking->second.count(human);
    }
    if (failing.count(request.task_id) || blocked) return absl::FailedPreconditionError("no path: the human is in the way");
    action::ActionPlan plan;
    plan.object_id = "cube-for-" + request.task_id;
    plan.cost_rad = 1.5;
    return plan;
  }
};

// Workers that do what they are dispatched: start at once, take the duration the script gives (the
// nominal one by default), refuse the tasks listed.
struct ScriptedWorkers {
  std::function<double(const model::TaskDuration&, const std::string& task)> duration =
      [](const model::TaskDuration& d, const std::string&) { return d.nominal_s; };
  std::set<std::string> refusing;
  double safety_hold_s = 0.0;  // per robot task
};

struct ExecutionRun {
  ExecutionState state;
  std::vector<ExecutionEvent> history;
  ExecutionMetrics metrics;
  std::map<std::string, std::string> done_by;  // task -> worker
  std::vector<TaskProgress> progress;
  std::string failure;
  model::ProcessPlan initial_plan;
  model::ProcessPlan plan;  // the last one
  std::vector<std::pair<double, Dispatch>> dispatches;  // with when they were sent
  std::vector<ReplanRecord> replans;
};

// Called after each replan with the executive, the time and the plan the replan replaced.
using ReplanHook = std::function<void(const Executive&, double now_s, const model::ProcessPlan& replaced)>;

ExecutionRun Execute(const model::ProcessModel& m, ScriptedWorkers workers, ScriptedActionPlanner& planner,
                     ExecutiveOptions options = {}, std::optional<model::ProcessPlan> initial_plan = std::nullopt,
                     const ReplanHook& on_replan = {}) {
  VirtualClock clock;
  std::map<std::string, std::string> done_by;
  options.on_task_done = [&](const TaskProgress& p) {
    done_by[p.task_id] = p.worker_id;
    return p.object_id;
  };
  auto executive = Executive::Start(m, initial_plan ? *initial_plan : PlanOf(m, options.replanning), clock, planner, options);
  EXPECT_TRUE(executive.ok()) << executive.status();
  model::ProcessPlan replaced = (*executive)->plan();
  size_t replans_seen = 0;
  auto after_call = [&] {
    if (on_replan && (*executive)->replans().size() != replans_seen) on_replan(**executive, clock.NowS(), replaced);
    replans_seen = (*executive)->replans().size();
    replaced = (*executive)->plan();
  };
  std::multimap<double, WorkerEvent> pending;  // worker reports by time
  std::vector<std::pair<double, Dispatch>> dispatches;
  for (int step = 0; step < 10000 && (*executive)->state() == ExecutionState::kRunning; ++step) {
    const std::vector<Dispatch> sent = (*executive)->Step();
    after_call();
    for (const Dispatch& dispatch : sent) {
      const double now = clock.NowS();
      if (workers.refusing.count(dispatch.task_id) && dispatch.worker_id == "human") {
        pending.insert({now, {WorkerEventKind::kRefused, dispatch.worker_id, dispatch.task_id, now, {}, 0.0, "busy"}});
        continue;
      }
      const model::Task& task = *std::find_if(m.tasks.begin(), m.tasks.end(), [&](const auto& t) { return t.id == dispatch.task_id; });
      const auto duration = *std::find_if(task.durations.begin(), task.durations.end(),
                                          [&](const auto& d) { return d.worker_id == dispatch.worker_id; });
      // A worker starts when its dispatch says it may (a robot once its action is planned).
      const double start = std::max(now, dispatch.start_window.lower_s);
      const double end = start + workers.duration(duration, task.id);
      dispatches.push_back({now, dispatch});
      pending.insert({start, {WorkerEventKind::kStarted, dispatch.worker_id, dispatch.task_id, start, {}, 0.0, {}}});
      const bool robot = dispatch.action.has_value();
      pending.insert({end, {WorkerEventKind::kFinished, dispatch.worker_id, dispatch.task_id, end,
                            robot ? dispatch.action->object_id : "", robot ? workers.safety_hold_s : 0.0, {}}});
    }
    const double next = std::min(pending.empty() ? temporal::kInfinity : pending.begin()->first, (*executive)->NextDueS());
    if (!std::isfinite(next)) break;
    EXPECT_TRUE(clock.AdvanceTo(std::max(next, clock.NowS())).ok());
    while (!pending.empty() && pending.begin()->first <= clock.NowS()) {
      const WorkerEvent event = pending.begin()->second;
      pending.erase(pending.begin());
      const absl::Status status = (*executive)->Report(event);
      after_call();
      // A worker's report about a task that a replan has since moved elsewhere is refused, and said so.
      EXPECT_TRUE(status.ok() || (*executive)->state() != ExecutionState::kRunning) << status;
    }
  }
  return {(*executive)->state(), (*executive)->history(), (*executive)->Metrics(), done_by, (*executive)->Progress(),
          (*executive)->failure(), (*executive)->initial_plan(), (*executive)->plan(), dispatches,
          (*executive)->replans()};
}

int Count(const ExecutionRun& run, ExecutionEventKind kind) {
  return static_cast<int>(std::count_if(run.history.begin(), run.history.end(), [&](const auto& e) { return e.kind == kind; }));
}

void ExpectEveryTaskDoneOnceByAnAllowedWorker(const model::ProcessModel& m, const ExecutionRun& run) {
  ASSERT_EQ(run.done_by.size(), m.tasks.size());
  for (const model::Task& task : m.tasks) {
    const std::string& worker = run.done_by.at(task.id);
    EXPECT_TRUE(std::any_of(task.durations.begin(), task.durations.end(), [&](const auto& d) { return d.worker_id == worker; }))
        << task.id << " done by " << worker;
  }
  EXPECT_EQ(Count(run, ExecutionEventKind::kFinished), static_cast<int>(m.tasks.size()));
}

TEST(Executive, DurationsInsideTheirBoundsAreAbsorbedWithoutReplanning) {
  const model::ProcessModel m = CellModel();
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE(seed);
    std::mt19937_64 random(seed);
    ScriptedWorkers workers;
    workers.duration = [&](const model::TaskDuration& d, const std::string&) {
      return std::uniform_real_distribution<double>(d.min_s(), d.max_s())(random);
    };
    ScriptedActionPlanner planner;
    const ExecutionRun run = Execute(m, workers, planner);
    ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
    ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
    EXPECT_EQ(run.metrics.replans, 0);
    EXPECT_EQ(Count(run, ExecutionEventKind::kOverrun), 0);
    EXPECT_EQ(run.metrics.tasks_outside_bounds, 0);
  }
}

TEST(Executive, AFixedDurationPlanIsHeldToItsNominalDurationsAndReplansAtEveryDeviation) {
  const model::ProcessModel m = CellModel();
  ExecutiveOptions options;
  options.replanning.fixed_durations = true;
  // As planned: nothing to replan.
  ScriptedActionPlanner planner;
  const ExecutionRun nominal = Execute(m, {}, planner, options);
  ASSERT_EQ(nominal.state, ExecutionState::kSucceeded) << nominal.failure;
  EXPECT_EQ(nominal.metrics.replans, 0);
  // Every task 10 % past its nominal duration, well inside the model's bounds: the flexible plan absorbs it,
  // the fixed one does not.
  ScriptedWorkers late;
  late.duration = [](const model::TaskDuration& d, const std::string&) { return std::min(d.max_s(), 1.1 * d.nominal_s); };
  const ExecutionRun fixed = Execute(m, late, planner, options);
  ASSERT_EQ(fixed.state, ExecutionState::kSucceeded) << fixed.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, fixed);
  EXPECT_GT(fixed.metrics.replans, 0);
  EXPECT_GT(Count(fixed, ExecutionEventKind::kOverrun), 0);
  const ExecutionRun flexible = Execute(m, late, planner);
  ASSERT_EQ(flexible.state, ExecutionState::kSucceeded) << flexible.failure;
  EXPECT_EQ(flexible.metrics.replans, 0);
}

// The workers' task sequences of a plan, without the tasks `model` no longer has.
std::map<std::string, std::vector<std::string>> Sequences(const model::ProcessPlan& plan,
                                                         const model::ProcessModel* model = nullptr) {
  std::set<std::string> kept;
  if (model) {
    for (const model::Task& task : model->tasks) kept.insert(task.id);
  }
  std::map<std::string, std::vector<std::string>> sequences;
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id.empty()) continue;
    for (const auto& token : timeline.tokens) {
      if (!model || kept.count(token.value)) sequences[timeline.worker_id].push_back(token.value);
    }
  }
  return sequences;
}

// The human ends every task early, inside the flexible plan's bounds; the robot takes its nominal time.
ScriptedWorkers HumanEndingEarly() {
  ScriptedWorkers workers;
  workers.duration = [](const model::TaskDuration& d, const std::string&) {
    return d.worker_id == "human" ? std::max(d.min_s(), d.nominal_s - 1.5) : d.nominal_s;
  };
  return workers;
}

// The human's first task ends 1.5 s past its longest duration; the rest take their nominal time.
ScriptedWorkers FirstHumanTaskLate(const model::ProcessModel& m) {
  ScriptedWorkers workers;
  auto late = std::make_shared<std::set<std::string>>();
  workers.duration = [late](const model::TaskDuration& d, const std::string& task) {
    if (d.worker_id != "human" || !late->empty()) return d.nominal_s;
    late->insert(task);
    return d.max_s() + 1.5;
  };
  (void)m;
  return workers;
}

TEST(Executive, AFixedDurationPlanStartsEveryTaskAtItsPlannedStartWhenWorkersEndEarly) {
  const model::ProcessModel m = CellModel();
  ExecutiveOptions options;
  options.replanning.fixed_durations = true;
  ScriptedActionPlanner planner;
  const ExecutionRun fixed = Execute(m, HumanEndingEarly(), planner, options);
  ASSERT_EQ(fixed.state, ExecutionState::kSucceeded) << fixed.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, fixed);
  EXPECT_EQ(fixed.metrics.replans, 0);
  EXPECT_EQ(Count(fixed, ExecutionEventKind::kOverrun), 0);
  std::map<std::string, double> planned_start;
  for (const auto& timeline : fixed.initial_plan.timelines) {
    for (const auto& token : timeline.tokens) planned_start[token.value] = token.expected_start_s;
  }
  for (const TaskProgress& task : fixed.progress) {
    ASSERT_TRUE(task.actual_start_s.has_value()) << task.task_id;
    EXPECT_NEAR(*task.actual_start_s, planned_start.at(task.task_id), 1e-6) << task.task_id;
  }
  EXPECT_EQ(fixed.metrics.tasks_outside_bounds, 0) << "an early end is inside a held schedule's bounds";
  // The flexible plan starts a task once the one before it ends: the human's early ends gain it time.
  const ExecutionRun flexible = Execute(m, HumanEndingEarly(), planner);
  ASSERT_EQ(flexible.state, ExecutionState::kSucceeded) << flexible.failure;
  EXPECT_EQ(flexible.metrics.replans, 0);
  EXPECT_LT(flexible.metrics.process_time_s, fixed.metrics.process_time_s - 1.0);
}

TEST(Executive, AFixedDurationReplanIsItsPlannersFirstPlanFromScratch) {
  const model::ProcessModel m = CellModel();
  ExecutiveOptions options;
  options.replanning.fixed_durations = true;
  ScriptedActionPlanner planner;
  Termination cap;
  cap.max_iterations = 20000;
  int replans = 0, a_warm_start_would_differ = 0;
  // Started from the optimized plan, which the fixed-duration planner's own first plan is not.
  const ExecutionRun run = Execute(m, FirstHumanTaskLate(m), planner, options, PlanOf(m),
                                   [&](const Executive& executive, double now_s, const model::ProcessPlan& replaced) {
    ++replans;
    auto remaining = executive.RemainingModel(now_s);
    ASSERT_TRUE(remaining.ok()) << remaining.status();
    process::ProcessPlanningOptions scratch;
    scratch.fixed_durations = true;
    auto expected = process::PlanProcess(*remaining, scratch, cap);
    ASSERT_TRUE(expected.ok()) << expected.status();
    EXPECT_EQ(Sequences(executive.plan()), Sequences(expected->plan));
    scratch.warm_start = replaced;
    auto warm = process::PlanProcess(*remaining, scratch, cap);
    ASSERT_TRUE(warm.ok()) << warm.status();
    a_warm_start_would_differ += Sequences(warm->plan) != Sequences(expected->plan);
  });
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
  EXPECT_GE(replans, 1);
  EXPECT_GE(a_warm_start_would_differ, 1) << "the case must tell a replan from scratch from a warm-started one";
}

TEST(Executive, AFeasiblePlanIsRepairedNotReoptimizedAfterAnOverrun) {
  const model::ProcessModel m = CellModel();
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE(seed);
    ExecutiveOptions options;
    options.replanning.strategy = timeline::Strategy::kFeasible;
    options.replanning.seed = seed;
    process::ProcessPlanningOptions feasible;
    feasible.strategy = timeline::Strategy::kFeasible;
    feasible.seed = seed;
    Termination cap;
    cap.max_iterations = 20000;
    const model::ProcessPlan first = ValueOf(process::PlanProcess(m, feasible, cap), "PlanProcess").plan;
    ScriptedActionPlanner planner;
    int replans = 0;
    const ExecutionRun run = Execute(m, FirstHumanTaskLate(m), planner, options, first,
                                     [&](const Executive& executive, double now_s, const model::ProcessPlan& replaced) {
      ++replans;
      auto remaining = executive.RemainingModel(now_s);
      ASSERT_TRUE(remaining.ok()) << remaining.status();
      // Each worker keeps its tasks, in their order: re-timed only.
      EXPECT_EQ(Sequences(executive.plan()), Sequences(replaced, &*remaining));
    });
    ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
    ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
    EXPECT_GE(replans, 1);
    model::ProcessModel last_planned;
    for (const auto& [worker, tasks] : Sequences(run.plan)) {
      for (const std::string& task : tasks) last_planned.tasks.push_back({task, {}});
    }
    EXPECT_EQ(Sequences(run.plan), Sequences(first, &last_planned)) << "the first plan's allocation is kept throughout";
  }
}

TEST(Executive, ChargedPlanningLatencyDelaysTheDispatchesThatWaitForIt) {
  const model::ProcessModel m = CellModel();
  ExecutiveOptions options;
  options.latency = {PlanningLatency::Charge::kFixed, 3.0, 2.0};
  ScriptedActionPlanner planner;
  const ExecutionRun run = Execute(m, FirstHumanTaskLate(m), planner, options);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
  ASSERT_GE(run.replans.size(), 1u);
  int robot_dispatches = 0;
  for (const auto& [sent_s, dispatch] : run.dispatches) {
    if (dispatch.worker_id == "robot") {
      ++robot_dispatches;
      EXPECT_GE(dispatch.start_window.lower_s, sent_s + 2.0 - 1e-9) << dispatch.task_id << ": its action takes 2 s";
    }
    for (const ReplanRecord& replan : run.replans) {
      EXPECT_FALSE(sent_s >= replan.time_s && sent_s < replan.time_s + 3.0 - 1e-9)
          << dispatch.task_id << " sent at " << sent_s << ", during the replan of " << replan.time_s << " s";
    }
  }
  for (const ReplanRecord& replan : run.replans) EXPECT_EQ(replan.latency_s, 3.0);
  EXPECT_NEAR(run.metrics.planning_latency_s, 3.0 * static_cast<double>(run.replans.size()) + 2.0 * robot_dispatches, 1e-9);
  // Nothing charged by default: the same run is shorter.
  ScriptedActionPlanner free_planner;
  const ExecutionRun free = Execute(m, FirstHumanTaskLate(m), free_planner);
  ASSERT_EQ(free.state, ExecutionState::kSucceeded) << free.failure;
  EXPECT_EQ(free.metrics.planning_latency_s, 0.0);
  EXPECT_LT(free.metrics.process_time_s, run.metrics.process_time_s);
}

TEST(Executive, MeasuredLatencyDelaysARobotTaskByItsActionsPlanningTime) {
  const model::ProcessModel m = CellModel();
  ExecutiveOptions options;
  options.latency.charge = PlanningLatency::Charge::kMeasured;
  ScriptedActionPlanner planner;
  planner.takes = std::chrono::milliseconds(20);
  const ExecutionRun run = Execute(m, {}, planner, options);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  int robot_dispatches = 0;
  for (const auto& [sent_s, dispatch] : run.dispatches) {
    if (dispatch.worker_id != "robot") continue;
    ++robot_dispatches;
    EXPECT_GE(dispatch.start_window.lower_s, sent_s + 0.020) << dispatch.task_id;
  }
  EXPECT_GT(robot_dispatches, 0);
  EXPECT_GE(run.metrics.planning_latency_s, 0.020 * robot_dispatches);
}

TEST(Executive, MetricsAddUp) {
  const model::ProcessModel m = CellModel();
  ScriptedWorkers workers;
  workers.safety_hold_s = 0.5;
  ScriptedActionPlanner planner;
  const ExecutionRun run = Execute(m, workers, planner);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  double robot_end = 0.0, human_end = 0.0;
  int robot_tasks = 0;
  for (const TaskProgress& p : run.progress) {
    ASSERT_TRUE(p.actual_end_s.has_value());
    if (p.worker_id == "robot") {
      robot_end = std::max(robot_end, *p.actual_end_s);
      ++robot_tasks;
    } else {
      human_end = std::max(human_end, *p.actual_end_s);
    }
  }
  const ExecutionMetrics& metrics = run.metrics;
  EXPECT_DOUBLE_EQ(metrics.robot_time_s, robot_end);
  EXPECT_DOUBLE_EQ(metrics.human_time_s, human_end);
  EXPECT_DOUBLE_EQ(metrics.process_time_s, std::max(robot_end, human_end));
  EXPECT_DOUBLE_EQ(metrics.safety_stop_time_s, 0.5 * robot_tasks);
  EXPECT_DOUBLE_EQ(metrics.robot_distance_rad, 1.5 * robot_tasks);
  EXPECT_NEAR(metrics.idle_time_percent, 100.0 * std::abs(robot_end - human_end) / metrics.process_time_s, 1e-9);
  EXPECT_NEAR(metrics.concurrent_time_percent,
              100.0 * (std::min(robot_end, human_end) - 0.5 * robot_tasks) / metrics.process_time_s, 1e-9);
  // With nominal durations the execution takes what the plan expected.
  EXPECT_NEAR(metrics.process_time_s, PlanOf(m).makespan_s, 1e-6);
}

TEST(Executive, ALateHumanCausesOneReplanAndTheProcessStillFinishes) {
  const model::ProcessModel m = CellModel();
  const model::ProcessPlan plan = PlanOf(m);
  std::string late;  // the human's first task
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id == "human") late = timeline.tokens.front().value;
  }
  ScriptedWorkers workers;
  workers.duration = [&](const model::TaskDuration& d, const std::string& task) {
    return task == late ? d.max_s() + 3.0 : d.nominal_s;
  };
  ScriptedActionPlanner planner;
  const ExecutionRun run = Execute(m, workers, planner);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
  EXPECT_EQ(run.metrics.replans, 1);
  EXPECT_EQ(Count(run, ExecutionEventKind::kOverrun), 1);
  const auto overrun = std::find_if(run.history.begin(), run.history.end(),
                                    [](const auto& e) { return e.kind == ExecutionEventKind::kOverrun; });
  EXPECT_EQ(overrun->task_id, late);
  // Detected when its longest duration ran out, not when it finally ended.
  const auto& duration = m.tasks[std::stoi(late.substr(4))].durations.back();
  EXPECT_NEAR(overrun->time_s, duration.max_s(), 0.01);
}

// The task values of `worker`'s timeline in `plan`, in order.
std::vector<std::string> TasksOf(const model::ProcessPlan& plan, const std::string& worker) {
  std::vector<std::string> tasks;
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id != worker) continue;
    for (const auto& token : timeline.tokens) tasks.push_back(token.value);
  }
  return tasks;
}

TEST(Executive, TheInitialPlanIsKeptThroughAReplan) {
  const model::ProcessModel m = CellModel();
  const model::ProcessPlan plan = PlanOf(m);
  const std::string late = TasksOf(plan, "human").front();
  ScriptedWorkers workers;
  workers.duration = [&](const model::TaskDuration& d, const std::string& task) {
    return task == late ? d.max_s() + 3.0 : d.nominal_s;
  };
  ScriptedActionPlanner planner;
  const ExecutionRun run = Execute(m, workers, planner);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ASSERT_EQ(run.metrics.replans, 1);
  // The replan covers only what was left; the initial plan is the one started, every task in it.
  EXPECT_LT(TasksOf(run.plan, "human").size() + TasksOf(run.plan, "robot").size(), m.tasks.size());
  EXPECT_EQ(TasksOf(run.initial_plan, "human"), TasksOf(plan, "human"));
  EXPECT_EQ(TasksOf(run.initial_plan, "robot"), TasksOf(plan, "robot"));
  EXPECT_DOUBLE_EQ(run.initial_plan.makespan_s, plan.makespan_s);
  EXPECT_DOUBLE_EQ(run.metrics.planned_makespan_s, plan.makespan_s);
}

TEST(Executive, TasksOutsideTheirBoundsAreCountedAndOnesAtTheirBoundsAreNot) {
  const model::ProcessModel m = CellModel();
  const model::ProcessPlan plan = PlanOf(m);
  const std::vector<std::string> human = TasksOf(plan, "human");
  const std::vector<std::string> robot = TasksOf(plan, "robot");
  ASSERT_GE(human.size(), 2u);
  const std::string late = human[0];       // past its longest duration
  const std::string at_bound = human[1];   // at its longest duration exactly: on time
  const std::string early = robot.front(); // short of its shortest duration
  ScriptedWorkers workers;
  workers.duration = [&](const model::TaskDuration& d, const std::string& task) {
    if (task == late) return d.max_s() + 3.0;
    if (task == at_bound) return d.max_s();
    if (task == early) return d.min_s() - 0.5;
    return d.nominal_s;
  };
  ScriptedActionPlanner planner;
  const ExecutionRun run = Execute(m, workers, planner);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
  EXPECT_EQ(run.metrics.tasks_outside_bounds, 2);
}

TEST(Executive, ARefusedTaskMovesToTheRobotWhenTheAllocationAllows) {
  const model::ProcessModel m = CellModel();
  const model::ProcessPlan plan = PlanOf(m);
  std::string shared_on_human;
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id != "human") continue;
    for (const auto& token : timeline.tokens) {
      if (std::stoi(token.value.substr(4)) % 3 == 2) shared_on_human = token.value;
    }
  }
  ASSERT_FALSE(shared_on_human.empty()) << "the plan gives the human no shared task";
  ScriptedWorkers workers;
  workers.refusing = {shared_on_human};
  ScriptedActionPlanner planner;
  const ExecutionRun run = Execute(m, workers, planner);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
  EXPECT_EQ(run.done_by.at(shared_on_human), "robot");
  EXPECT_EQ(Count(run, ExecutionEventKind::kRefused), 1);
  EXPECT_EQ(Count(run, ExecutionEventKind::kReallocated), 1);
  EXPECT_EQ(run.metrics.replans, 1);
}

TEST(Executive, ARefusedTaskNoOtherWorkerMayDoFailsTheExecutionNamingIt) {
  const model::ProcessModel m = CellModel();
  ScriptedWorkers workers;
  workers.refusing = {"task1"};  // human only
  ScriptedActionPlanner planner;
  const ExecutionRun run = Execute(m, workers, planner);
  EXPECT_EQ(run.state, ExecutionState::kFailed);
  EXPECT_THAT(run.failure, HasSubstr("task task1: refused by human (busy)"));
  EXPECT_THAT(run.failure, HasSubstr("no other worker may do it"));
}

TEST(Executive, AnUnplannableRobotActionIsRetriedThenMovedToTheHuman) {
  const model::ProcessModel m = CellModel();
  const model::ProcessPlan plan = PlanOf(m);
  std::string shared_on_robot;
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id != "robot") continue;
    for (const auto& token : timeline.tokens) {
      if (std::stoi(token.value.substr(4)) % 3 == 2) shared_on_robot = token.value;
    }
  }
  ASSERT_FALSE(shared_on_robot.empty()) << "the plan gives the robot no shared task";
  ScriptedActionPlanner planner;
  planner.failing = {shared_on_robot};
  ExecutiveOptions options;
  options.robot_action_attempts = 3;
  options.robot_action_attempts_beside_human = 3;  // the same budget whether a human works beside or not
  options.retry_wait_s = 1.5;
  const ExecutionRun run = Execute(m, {}, planner, options);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
  EXPECT_EQ(run.done_by.at(shared_on_robot), "human");
  // Two retries on one of the budgets, at most two more on the other.
  EXPECT_GE(Count(run, ExecutionEventKind::kActionRetry), 2);
  EXPECT_LE(Count(run, ExecutionEventKind::kActionRetry), 4);
  EXPECT_EQ(Count(run, ExecutionEventKind::kReallocated), 1);
  // The retries were a wait apart.
  std::vector<double> attempts;
  for (const auto& e : run.history) {
    if (e.task_id == shared_on_robot && (e.kind == ExecutionEventKind::kActionRetry || e.kind == ExecutionEventKind::kReallocated)) {
      attempts.push_back(e.time_s);
    }
  }
  ASSERT_GE(attempts.size(), 3u);
  // The retries were a wait apart at least (one beside a human waits for the human's task instead).
  for (size_t i = 1; i < attempts.size(); ++i) EXPECT_GE(attempts[i] - attempts[i - 1], 1.5 - 1e-9);
}

TEST(Executive, ARobotTaskBlockedBesideAHumanWaitsForItWhileTheRobotDoesAnotherTask) {
  const model::ProcessModel m = CellModel();
  const model::ProcessPlan plan = PlanOf(m);
  std::string first_robot_task;
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id == "robot" && !timeline.tokens.empty()) first_robot_task = timeline.tokens.front().value;
  }
  ASSERT_FALSE(first_robot_task.empty());
  ScriptedActionPlanner planner;
  planner.failing_beside_human = {first_robot_task};
  const ExecutionRun run = Execute(m, {}, planner);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
  // When it was blocked, and the human tasks under way then.
  const auto blocked = std::find_if(run.history.begin(), run.history.end(), [&](const ExecutionEvent& e) {
    return e.kind == ExecutionEventKind::kActionRetry && e.task_id == first_robot_task;
  });
  ASSERT_NE(blocked, run.history.end()) << first_robot_task << " was never planned beside a human task";
  double humans_end = 0.0;
  for (const TaskProgress& task : run.progress) {
    if (task.worker_id == "human" && *task.actual_start_s <= blocked->time_s && *task.actual_end_s > blocked->time_s) {
      humans_end = std::max(humans_end, *task.actual_end_s);
    }
  }
  ASSERT_GT(humans_end, blocked->time_s);
  double dispatched_s = -1.0;
  bool another_meanwhile = false;
  for (const auto& [sent_s, dispatch] : run.dispatches) {
    if (dispatch.task_id == first_robot_task) dispatched_s = sent_s;
    if (dispatch.worker_id == "robot" && dispatch.task_id != first_robot_task && sent_s >= blocked->time_s &&
        sent_s < humans_end && dispatched_s < 0.0) {
      another_meanwhile = true;
    }
  }
  EXPECT_GE(dispatched_s, humans_end - 1e-9) << "dispatched before the human task beside it ended";
  EXPECT_TRUE(another_meanwhile) << "the robot idled while its task waited";
  EXPECT_EQ(Count(run, ExecutionEventKind::kReallocated), 0);
}

// The pairs of a plan that overlap in its expected schedule, robot's task first.
std::vector<std::pair<std::string, std::string>> OverlappingPairs(const model::ProcessPlan& plan) {
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const auto& robot : plan.timelines) {
    if (robot.worker_id != "robot") continue;
    for (const auto& human : plan.timelines) {
      if (human.worker_id != "human") continue;
      for (const auto& r : robot.tokens) {
        for (const auto& h : human.tokens) {
          if (r.expected_start_s < h.expected_end_s - 1e-6 && h.expected_start_s < r.expected_end_s - 1e-6) {
            pairs.emplace_back(r.value, h.value);
          }
        }
      }
    }
  }
  return pairs;
}

// Makes each pair that overlaps in the plan of `m` block: `planner` cannot plan the robot's action beside the
// human's task, and `m` has a synergy entry for it, `flagged` blocking or not. False when no pair overlaps.
bool BlockOverlappingPairs(model::ProcessModel& m, ScriptedActionPlanner& planner, bool flagged) {
  const std::vector<std::pair<std::string, std::string>> overlapping = OverlappingPairs(PlanOf(m));
  for (const auto& [robot, human] : overlapping) {
    m.synergy.push_back({robot, human, 5.0, flagged});
    planner.blocked_by[robot].insert(human);
  }
  return !overlapping.empty();
}

// No pair that `planner` blocks ran side by side in `run`.
void ExpectNoBlockingPairSideBySide(const ExecutionRun& run, const ScriptedActionPlanner& planner) {
  for (const TaskProgress& robot : run.progress) {
    if (robot.worker_id != "robot" || !planner.blocked_by.count(robot.task_id)) continue;
    for (const TaskProgress& human : run.progress) {
      if (human.worker_id != "human" || !planner.blocked_by.at(robot.task_id).count(human.task_id)) continue;
      EXPECT_TRUE(*robot.actual_end_s <= *human.actual_start_s + 1e-9 ||
                  *human.actual_end_s <= *robot.actual_start_s + 1e-9)
          << robot.task_id << " ran beside " << human.task_id;
    }
  }
}

// Pairs the model knows to block (the robot's action cannot be planned beside the human's task) are
// ordered by the plan, and the executive dispatches the later one only once the earlier has ended: with
// every duration inside its bounds there is no blocked action and no replan. Without the flag, the same
// pairs are planned side by side and the robot's action is blocked.
TEST(Executive, APlanThatKnowsItsBlockingPairsRunsWithoutBlockedActionsOrReplans) {
  model::ProcessModel m = CellModel();
  ScriptedActionPlanner planner;
  ASSERT_TRUE(BlockOverlappingPairs(m, planner, /*flagged=*/false));
  const auto in_bounds = [](std::uint64_t seed) {
    ScriptedWorkers workers;
    workers.duration = [random = std::make_shared<std::mt19937_64>(seed)](const model::TaskDuration& d,
                                                                          const std::string&) {
      return std::uniform_real_distribution<double>(d.min_s(), d.max_s())(*random);
    };
    return workers;
  };
  int blocked_unflagged = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const ExecutionRun run = Execute(m, in_bounds(seed), planner);
    blocked_unflagged += Count(run, ExecutionEventKind::kActionRetry);
  }
  EXPECT_GT(blocked_unflagged, 0) << "the case needs actions that the pairs block when planned side by side";

  for (model::SynergyEntry& entry : m.synergy) entry.blocking = true;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE(seed);
    const ExecutionRun run = Execute(m, in_bounds(seed), planner);
    ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
    ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
    EXPECT_EQ(Count(run, ExecutionEventKind::kActionRetry), 0);
    EXPECT_EQ(run.metrics.replans, 0);
    ExpectNoBlockingPairSideBySide(run, planner);
  }
}

// Human tasks that overrun make the executive replan while a task of a blocking pair is under way: each
// replan keeps it first, the pairs still never run side by side, and the process finishes.
TEST(Executive, ReplansWhileATaskOfABlockingPairIsUnderWayKeepItFirst) {
  model::ProcessModel m = CellModel();
  ScriptedActionPlanner planner;
  ASSERT_TRUE(BlockOverlappingPairs(m, planner, /*flagged=*/true));
  ScriptedWorkers late;
  late.duration = [](const model::TaskDuration& d, const std::string&) {
    return d.worker_id == "human" ? d.max_s() + 1.5 : d.nominal_s;
  };
  const ExecutionRun run = Execute(m, late, planner);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
  EXPECT_GT(run.metrics.replans, 0) << "the case needs replans while tasks are under way";
  ExpectNoBlockingPairSideBySide(run, planner);
}

TEST(Executive, AnActionBlockedBesideAHumanWaitsForTheHumanInsteadOfGivingUp) {
  const model::ProcessModel m = CellModel();
  ScriptedActionPlanner planner;
  planner.failing_beside_human = {"task0"};  // robot only: giving up would fail the execution
  ExecutiveOptions options;
  options.robot_action_attempts = 1;
  options.retry_wait_s = 0.5;
  // Waiting beside the human may last longer than the human's whole share of the plan (at most 9 tasks
  // of at most 9 s): the human's work ends, and the robot's action with it, before the budget does.
  options.robot_action_attempts_beside_human = 200;
  const ExecutionRun run = Execute(m, {}, planner, options);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ExpectEveryTaskDoneOnceByAnAllowedWorker(m, run);
  EXPECT_EQ(run.done_by.at("task0"), "robot");
  EXPECT_EQ(Count(run, ExecutionEventKind::kReallocated), 0);
  EXPECT_GE(Count(run, ExecutionEventKind::kActionRetry), 1) << "task0 was never planned beside a human task";
}

TEST(Executive, AnUnplannableRobotOnlyTaskFailsTheExecutionNamingWhy) {
  const model::ProcessModel m = CellModel();
  ScriptedActionPlanner planner;
  planner.failing = {"task0"};  // robot only
  const ExecutionRun run = Execute(m, {}, planner);
  EXPECT_EQ(run.state, ExecutionState::kFailed);
  EXPECT_THAT(run.failure, HasSubstr("task task0: its action cannot be planned: no path: the human is in the way; no other worker may do it"));
}

TEST(Executive, TheRobotIsToldWhatTheHumanIsDoing) {
  const model::ProcessModel m = CellModel();
  ScriptedActionPlanner planner;
  const ExecutionRun run = Execute(m, {}, planner);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded);
  const bool some_concurrent = std::any_of(planner.requests.begin(), planner.requests.end(),
                                           [](const auto& r) { return !r.concurrent_human_tasks.empty(); });
  EXPECT_TRUE(some_concurrent);
  for (const auto& request : planner.requests) {
    for (const auto& task : request.concurrent_human_tasks) EXPECT_EQ(run.done_by.at(task), "human") << task;
  }
}

TEST(Executive, AnEarlyEndOpensTheNextWindowEarly) {
  // Two tasks in sequence across workers: b may start as soon as a has ended.
  model::ProcessModel m;
  m.workers = {{"robot", model::WorkerKind::kRobot, {}}, {"human", model::WorkerKind::kHuman, {}}};
  m.tasks = {{"a", {{"human", 10.0, 4.0}}}, {"b", {{"robot", 5.0, 0.5}}}};
  m.targets = {{"all", {"a", "b"}}};
  m.precedences = {{"a", "b", 0.0}};
  ScriptedWorkers workers;
  workers.duration = [](const model::TaskDuration& d, const std::string& task) { return task == "a" ? d.min_s() : d.nominal_s; };
  ScriptedActionPlanner planner;
  const ExecutionRun run = Execute(m, workers, planner);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded);
  const auto dispatched_b = std::find_if(run.history.begin(), run.history.end(), [](const auto& e) {
    return e.kind == ExecutionEventKind::kDispatched && e.task_id == "b";
  });
  EXPECT_DOUBLE_EQ(dispatched_b->time_s, 6.0);
  EXPECT_DOUBLE_EQ(run.metrics.process_time_s, 11.0);
}

TEST(Executive, TheSameScriptGivesTheSameRun) {
  const model::ProcessModel m = CellModel();
  auto run_with_seed = [&](std::uint64_t seed) {
    std::mt19937_64 random(seed);
    ScriptedWorkers workers;
    workers.duration = [&](const model::TaskDuration& d, const std::string&) {
      return std::uniform_real_distribution<double>(d.min_s(), d.max_s() + 2.0)(random);
    };
    ScriptedActionPlanner planner;
    return Execute(m, workers, planner);
  };
  const ExecutionRun first = run_with_seed(5);
  const ExecutionRun second = run_with_seed(5);
  ASSERT_EQ(first.history.size(), second.history.size());
  for (size_t i = 0; i < first.history.size(); ++i) {
    EXPECT_EQ(first.history[i].kind, second.history[i].kind) << i;
    EXPECT_EQ(first.history[i].task_id, second.history[i].task_id) << i;
    EXPECT_DOUBLE_EQ(first.history[i].time_s, second.history[i].time_s) << i;
  }
}

WorkerEvent Event(WorkerEventKind kind, const std::string& worker, const std::string& task, double time_s) {
  WorkerEvent event;
  event.kind = kind;
  event.worker_id = worker;
  event.task_id = task;
  event.time_s = time_s;
  return event;
}

// The start the executive recorded for `task` (nullopt before it started).
std::optional<double> ActualStart(const Executive& executive, const std::string& task) {
  for (const TaskProgress& progress : executive.Progress()) {
    if (progress.task_id == task) return progress.actual_start_s;
  }
  ADD_FAILURE() << task << " is not a task of the execution";
  return std::nullopt;
}

// The cell's model started at 10 s on `clock`, workers' clocks allowed 0.5 s off; its first dispatches.
std::unique_ptr<Executive> StartWithSkewedWorkers(const model::ProcessModel& m, VirtualClock& clock,
                                                  ScriptedActionPlanner& planner, std::vector<Dispatch>& dispatches) {
  EXPECT_TRUE(clock.AdvanceTo(10.0).ok());
  ExecutiveOptions options;
  options.worker_clock_skew_s = 0.5;
  auto executive = Executive::Start(m, PlanOf(m), clock, planner, options);
  EXPECT_TRUE(executive.ok()) << executive.status();
  if (!executive.ok()) return nullptr;
  dispatches = (*executive)->Step();
  return *std::move(executive);
}

TEST(Executive, AWorkerClockALittleOffIsTakenAtTheDispatchOrNowAndOneFarOffIsRefused) {
  const model::ProcessModel m = CellModel();
  VirtualClock clock;
  ScriptedActionPlanner planner;
  std::vector<Dispatch> dispatches;
  auto executive = StartWithSkewedWorkers(m, clock, planner, dispatches);
  ASSERT_NE(executive, nullptr);
  ASSERT_GE(dispatches.size(), 2u);
  const absl::Status far =
      executive->Report(Event(WorkerEventKind::kStarted, dispatches[0].worker_id, dispatches[0].task_id, 9.0));
  EXPECT_EQ(far.code(), absl::StatusCode::kInvalidArgument) << far;
  EXPECT_THAT(std::string(far.message()), HasSubstr("before the task was dispatched (10 s)"));
  ASSERT_TRUE(
      executive->Report(Event(WorkerEventKind::kStarted, dispatches[0].worker_id, dispatches[0].task_id, 9.7)).ok());
  EXPECT_EQ(ActualStart(*executive, dispatches[0].task_id), 10.0);
  // Ahead: a little is taken now, far is refused.
  const absl::Status early =
      executive->Report(Event(WorkerEventKind::kStarted, dispatches[1].worker_id, dispatches[1].task_id, 11.0));
  EXPECT_EQ(early.code(), absl::StatusCode::kInvalidArgument) << early;
  EXPECT_THAT(std::string(early.message()), HasSubstr("is not a time up to now (10 s)"));
  ASSERT_TRUE(
      executive->Report(Event(WorkerEventKind::kStarted, dispatches[1].worker_id, dispatches[1].task_id, 10.3)).ok());
  EXPECT_EQ(ActualStart(*executive, dispatches[1].task_id), 10.0);
}

// Two workers' clocks a little apart: the later report stamped earlier keeps its worker's start, and the
// history, in the order the reports were taken, never goes back in time.
TEST(Executive, TheHistoryNeverGoesBackWhenAWorkersClockIsALittleBehind) {
  const model::ProcessModel m = CellModel();
  VirtualClock clock;
  ScriptedActionPlanner planner;
  std::vector<Dispatch> dispatches;
  auto executive = StartWithSkewedWorkers(m, clock, planner, dispatches);
  ASSERT_NE(executive, nullptr);
  ASSERT_GE(dispatches.size(), 2u);
  ASSERT_NE(dispatches[0].worker_id, dispatches[1].worker_id);
  ASSERT_TRUE(clock.AdvanceTo(10.4).ok());
  ASSERT_TRUE(
      executive->Report(Event(WorkerEventKind::kStarted, dispatches[0].worker_id, dispatches[0].task_id, 10.4)).ok());
  ASSERT_TRUE(
      executive->Report(Event(WorkerEventKind::kStarted, dispatches[1].worker_id, dispatches[1].task_id, 10.1)).ok());
  EXPECT_EQ(ActualStart(*executive, dispatches[1].task_id), 10.1);
  const std::vector<ExecutionEvent>& history = executive->history();
  ASSERT_GE(history.size(), 2u);
  for (std::size_t i = 1; i < history.size(); ++i) {
    EXPECT_GE(history[i].time_s, history[i - 1].time_s) << "event " << i << " of " << history.size();
  }
  EXPECT_EQ(history.back().task_id, dispatches[1].task_id);
  EXPECT_EQ(history.back().time_s, 10.4);
}

class BadReports : public ::testing::Test {
 protected:
  void SetUp() override {
    auto started = Executive::Start(model_, PlanOf(model_), clock_, planner_);
    ASSERT_TRUE(started.ok()) << started.status();
    executive_ = *std::move(started);
    dispatches_ = executive_->Step();
    ASSERT_FALSE(dispatches_.empty());
    ASSERT_TRUE(clock_.AdvanceTo(1.0).ok());
  }
  // The report must be refused with `code` and a message containing `words`, changing nothing.
  void ExpectRefused(const WorkerEvent& event, absl::StatusCode code, const std::string& words) {
    const size_t history = executive_->history().size();
    const absl::Status status = executive_->Report(event);
    EXPECT_EQ(status.code(), code) << status;
    EXPECT_THAT(std::string(status.message()), HasSubstr(words));
    EXPECT_EQ(executive_->history().size(), history);
    EXPECT_EQ(executive_->state(), ExecutionState::kRunning);
  }

  model::ProcessModel model_ = CellModel();
  VirtualClock clock_;
  ScriptedActionPlanner planner_;
  std::unique_ptr<Executive> executive_;
  std::vector<Dispatch> dispatches_;
};

TEST_F(BadReports, AreRefusedWithTheReasonAndChangeNothing) {
  const Dispatch& d = dispatches_.front();
  std::string other_worker = d.worker_id == "robot" ? "human" : "robot";
  ExpectRefused(Event(WorkerEventKind::kStarted, "welder", d.task_id, 0.5), absl::StatusCode::kInvalidArgument, "\"welder\" is not a worker");
  ExpectRefused(Event(WorkerEventKind::kStarted, d.worker_id, "task42", 0.5), absl::StatusCode::kInvalidArgument, "\"task42\" is not a task");
  ExpectRefused(Event(WorkerEventKind::kStarted, other_worker, d.task_id, 0.5), absl::StatusCode::kFailedPrecondition,
                "not dispatched to this worker");
  ExpectRefused(Event(WorkerEventKind::kFinished, d.worker_id, d.task_id, 0.5), absl::StatusCode::kFailedPrecondition,
                "not started yet");
  ExpectRefused(Event(WorkerEventKind::kStarted, d.worker_id, d.task_id, std::nan("")), absl::StatusCode::kInvalidArgument,
                "is not a time up to now");
  ExpectRefused(Event(WorkerEventKind::kStarted, d.worker_id, d.task_id, 5.0), absl::StatusCode::kInvalidArgument,
                "is not a time up to now");
  ExpectRefused(Event(WorkerEventKind::kStarted, d.worker_id, d.task_id, -3.0), absl::StatusCode::kInvalidArgument,
                "before the task was dispatched");
  WorkerEvent long_reason = Event(WorkerEventKind::kRefused, d.worker_id, d.task_id, 0.5);
  long_reason.reason = std::string(kMaxWorkerReasonBytes + 1, 'x');
  ExpectRefused(long_reason, absl::StatusCode::kInvalidArgument, "message: 1025 bytes");

  ASSERT_TRUE(executive_->Report(Event(WorkerEventKind::kStarted, d.worker_id, d.task_id, 0.5)).ok());
  ExpectRefused(Event(WorkerEventKind::kStarted, d.worker_id, d.task_id, 0.6), absl::StatusCode::kFailedPrecondition,
                "already started");
  ExpectRefused(Event(WorkerEventKind::kFinished, d.worker_id, d.task_id, 0.4), absl::StatusCode::kInvalidArgument,
                "before the task was started");
  ASSERT_TRUE(executive_->Report(Event(WorkerEventKind::kFinished, d.worker_id, d.task_id, 1.0)).ok());
  ExpectRefused(Event(WorkerEventKind::kFinished, d.worker_id, d.task_id, 1.0), absl::StatusCode::kFailedPrecondition,
                "the task is done");
}

TEST_F(BadReports, NoneAreTakenOnceCancelled) {
  executive_->Cancel("operator stop");
  EXPECT_EQ(executive_->state(), ExecutionState::kCancelled);
  EXPECT_EQ(executive_->failure(), "operator stop");
  const Dispatch& d = dispatches_.front();
  const absl::Status status = executive_->Report(Event(WorkerEventKind::kStarted, d.worker_id, d.task_id, 0.5));
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(executive_->Step().empty());
}

TEST_F(BadReports, AWithdrawnTaskIsPendingAgainOnItsWorkerAndDispatchedAnew) {
  const Dispatch& d = dispatches_.front();
  EXPECT_EQ(executive_->Withdraw("task42", "x").code(), absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(executive_->Report(Event(WorkerEventKind::kStarted, d.worker_id, d.task_id, 0.5)).ok());
  const int replans = executive_->Metrics().replans;
  ASSERT_TRUE(executive_->Withdraw(d.task_id, "cube moved 70 mm").ok());
  EXPECT_EQ(executive_->Metrics().replans, replans + 1);
  const auto withdrawn = std::find_if(executive_->history().begin(), executive_->history().end(),
                                      [](const ExecutionEvent& e) { return e.kind == ExecutionEventKind::kWithdrawn; });
  ASSERT_NE(withdrawn, executive_->history().end());
  EXPECT_EQ(withdrawn->detail, "cube moved 70 mm");
  // Its worker's report of the withdrawn run is refused; the task comes again, to the same worker.
  EXPECT_EQ(executive_->Report(Event(WorkerEventKind::kFinished, d.worker_id, d.task_id, 1.0)).code(),
            absl::StatusCode::kFailedPrecondition);
  bool again = false;
  for (int step = 0; step < 20 && !again; ++step) {
    for (const Dispatch& next : executive_->Step()) again = again || next.task_id == d.task_id;
    if (!again) {
      ASSERT_TRUE(clock_.AdvanceTo(clock_.NowS() + 0.5).ok());
    }
  }
  EXPECT_TRUE(again) << d.task_id << " was not dispatched again";
  EXPECT_EQ(executive_->Withdraw("task42", "x").code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(BadReports, ReopeningNeedsADoneTask) {
  const Dispatch& d = dispatches_.front();
  EXPECT_EQ(executive_->Reopen(d.task_id, "x").code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(executive_->Reopen("task42", "x").code(), absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(executive_->Report(Event(WorkerEventKind::kStarted, d.worker_id, d.task_id, 0.5)).ok());
  ASSERT_TRUE(executive_->Report(Event(WorkerEventKind::kFinished, d.worker_id, d.task_id, 1.0)).ok());
  const int replans = executive_->Metrics().replans;  // ending so early was one already
  ASSERT_TRUE(executive_->Reopen(d.task_id, "its cube left its slot").ok());
  EXPECT_EQ(executive_->Metrics().replans, replans + 1);
  const auto progress = executive_->Progress();
  const auto reopened = std::find_if(progress.begin(), progress.end(), [&](const auto& p) { return p.task_id == d.task_id; });
  EXPECT_EQ(reopened->status, TaskStatus::kPending);
  EXPECT_FALSE(reopened->actual_end_s.has_value());
  EXPECT_EQ(executive_->history().back().kind, ExecutionEventKind::kReplanned);
}

TEST(Executive, APlanThatDoesNotFitItsModelIsRefusedAtStart) {
  const model::ProcessModel m = CellModel();
  model::ProcessPlan plan = PlanOf(m);
  for (auto& timeline : plan.timelines) {
    if (timeline.worker_id == "human" && !timeline.tokens.empty()) timeline.tokens.pop_back();
  }
  VirtualClock clock;
  ScriptedActionPlanner planner;
  auto started = Executive::Start(m, plan, clock, planner);
  EXPECT_EQ(started.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(started.status().message()), HasSubstr("is done by nobody"));
}

// A worker that never starts what it was sent does not hold the task for good: past the dispatch timeout
// it is taken back as a refusal and re-allocated (NextDueS says when).
TEST(Executive, ADispatchNotStartedWithinTheTimeoutIsTakenBackAndReallocated) {
  const model::ProcessModel m = CellModel();
  ExecutiveOptions options;
  options.dispatch_timeout_s = 5.0;
  VirtualClock clock;
  ScriptedActionPlanner planner;
  auto started = Executive::Start(m, PlanOf(m), clock, planner, options);
  ASSERT_TRUE(started.ok()) << started.status();
  Executive& executive = **started;
  const std::vector<Dispatch> dispatches = executive.Step();
  ASSERT_FALSE(dispatches.empty());
  const Dispatch ignored = dispatches.front();
  // Every other dispatch is started; the first is never.
  for (size_t i = 1; i < dispatches.size(); ++i) {
    ASSERT_TRUE(executive.Report(Event(WorkerEventKind::kStarted, dispatches[i].worker_id, dispatches[i].task_id, 0.0)).ok());
  }
  EXPECT_LE(executive.NextDueS(), 5.0 + 1e-2);
  ASSERT_TRUE(clock.AdvanceTo(5.5).ok());
  executive.Step();
  const auto refusal = std::find_if(executive.history().begin(), executive.history().end(), [&](const ExecutionEvent& e) {
    return e.kind == ExecutionEventKind::kRefused && e.task_id == ignored.task_id;
  });
  ASSERT_NE(refusal, executive.history().end()) << ignored.task_id << " was not taken back";
  EXPECT_THAT(refusal->detail, HasSubstr("not started within 5 s of its dispatch"));
  EXPECT_EQ(executive.state(), ExecutionState::kRunning) << executive.failure();
  const bool reallocated = std::any_of(refusal, executive.history().end(), [&](const ExecutionEvent& e) {
    return e.kind == ExecutionEventKind::kReallocated && e.task_id == ignored.task_id;
  });
  EXPECT_TRUE(reallocated) << ignored.task_id << " was taken back but not re-allocated";
}

// A precedence's gap outlives its earlier task: replanned after row0 is done, row2 still starts no
// earlier than the gap after row0's last end (a release time of the remaining model).
TEST(Executive, APrecedenceGapAfterADoneTaskIsKeptThroughAReplan) {
  model::ProcessModel m = CellModel();
  m.precedences = {{"row0", "row2", 30.0}};
  ScriptedWorkers workers;
  // Every row1 task overruns: replans while row0 is done and row2 waits for its gap.
  workers.duration = [](const model::TaskDuration& d, const std::string& task) {
    const int t = std::stoi(task.substr(4));
    return t >= 3 && t < 6 ? d.max_s() + 3.0 : d.nominal_s;
  };
  ScriptedActionPlanner planner;
  int replans_in_the_gap = 0;
  const ReplanHook hook = [&](const Executive& executive, double, const model::ProcessPlan&) {
    bool row0_done = true;
    bool row2_waiting = false;
    for (const TaskProgress& task : executive.Progress()) {
      const int t = std::stoi(task.task_id.substr(4));
      if (t < 3) row0_done = row0_done && task.status == TaskStatus::kDone;
      if (t >= 6) row2_waiting = row2_waiting || task.status == TaskStatus::kPending;
    }
    if (row0_done && row2_waiting) ++replans_in_the_gap;
  };
  const ExecutionRun run = Execute(m, workers, planner, {}, std::nullopt, hook);
  ASSERT_EQ(run.state, ExecutionState::kSucceeded) << run.failure;
  ASSERT_GE(replans_in_the_gap, 1);
  double row0_end = 0.0;
  double row2_start = temporal::kInfinity;
  for (const TaskProgress& task : run.progress) {
    const int t = std::stoi(task.task_id.substr(4));
    if (t < 3) row0_end = std::max(row0_end, *task.actual_end_s);
    if (t >= 6) row2_start = std::min(row2_start, *task.actual_start_s);
  }
  EXPECT_GE(row2_start, row0_end + 30.0 - 1e-6);
}

// A clock that ran before the start (an offline phase) does not eat into the model's horizon: a replan
// counts it from the execution's start.
TEST(Executive, AReplanCountsTheHorizonFromTheExecutionsStart) {
  model::ProcessModel m = CellModel();
  m.max_process_time_s = 200.0;
  VirtualClock clock;
  ASSERT_TRUE(clock.AdvanceTo(250.0).ok());  // 250 s of offline work before the start, past the horizon
  ScriptedActionPlanner planner;
  auto started = Executive::Start(m, PlanOf(m), clock, planner);
  ASSERT_TRUE(started.ok()) << started.status();
  Executive& executive = **started;
  const std::vector<Dispatch> dispatches = executive.Step();
  ASSERT_FALSE(dispatches.empty());
  const Dispatch& d = dispatches.front();
  ASSERT_TRUE(executive.Report(Event(WorkerEventKind::kStarted, d.worker_id, d.task_id, 250.0)).ok());
  // Ending at once is outside its bounds: a replan at execution time 0.1 s, clock time 250.1 s.
  ASSERT_TRUE(clock.AdvanceTo(250.1).ok());
  ASSERT_TRUE(executive.Report(Event(WorkerEventKind::kFinished, d.worker_id, d.task_id, 250.1)).ok());
  EXPECT_EQ(executive.state(), ExecutionState::kRunning) << executive.failure();
  EXPECT_GE(executive.Metrics().replans, 1);
}

TEST(Executive, APlanWithANaNOrInvertedWindowIsRefusedAtStartNamingTheField) {
  const model::ProcessModel m = CellModel();
  VirtualClock clock;
  ScriptedActionPlanner planner;
  model::ProcessPlan nan_window = PlanOf(m);
  nan_window.timelines.front().tokens.front().end.upper_s = std::nan("");
  auto started = Executive::Start(m, nan_window, clock, planner);
  EXPECT_EQ(started.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(started.status().message()), HasSubstr("plan.timelines[0].tokens[0].end.upper_s: nan"));
  model::ProcessPlan inverted = PlanOf(m);
  model::PlannedToken& token = inverted.timelines.back().tokens.front();
  token.start = {token.start.lower_s + 5.0, token.start.lower_s};
  started = Executive::Start(m, inverted, clock, planner);
  EXPECT_EQ(started.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(started.status().message()), HasSubstr("is not an interval (lower > upper)"));
}

// The object a FINISHED report names is checked before anything changes, and a task whose effect cannot
// be recorded stays running.
TEST_F(BadReports, AFinishedReportWithAnObjectTheCheckRefusesOrARecordThatFailsChangesNothing) {
  ExecutiveOptions options;
  std::string refused_object = "cube-orange";
  std::vector<std::string> checked;
  options.check_used_object = [&](const TaskProgress& task) -> absl::Status {
    checked.push_back(task.object_id);
    if (task.object_id == refused_object) return absl::InvalidArgumentError("object_id: the slot wants blue");
    return absl::OkStatus();
  };
  bool store_fails = true;
  options.on_task_done = [&](const TaskProgress& task) -> absl::StatusOr<std::string> {
    if (store_fails) return absl::UnavailableError("the disk is full");
    return task.object_id;
  };
  VirtualClock clock;
  auto started = Executive::Start(model_, PlanOf(model_), clock, planner_, options);
  ASSERT_TRUE(started.ok()) << started.status();
  Executive& executive = **started;
  const std::vector<Dispatch> dispatches = executive.Step();
  ASSERT_FALSE(dispatches.empty());
  const Dispatch& d = dispatches.front();
  ASSERT_TRUE(executive.Report(Event(WorkerEventKind::kStarted, d.worker_id, d.task_id, 0.0)).ok());
  ASSERT_TRUE(clock.AdvanceTo(1.0).ok());
  const size_t history = executive.history().size();
  WorkerEvent wrong = Event(WorkerEventKind::kFinished, d.worker_id, d.task_id, 1.0);
  wrong.object_id = refused_object;
  // Check answers as Report would, at any time, and changes nothing either.
  EXPECT_EQ(executive.Check(wrong, 1.0).code(), absl::StatusCode::kInvalidArgument);
  const absl::Status refused = executive.Report(wrong);
  EXPECT_EQ(refused.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.message()), HasSubstr("FINISHED of task " + d.task_id));
  EXPECT_THAT(std::string(refused.message()), HasSubstr("the slot wants blue"));
  EXPECT_EQ(executive.history().size(), history);
  // A robot task's report without an object is checked with its action's.
  WorkerEvent unnamed = Event(WorkerEventKind::kFinished, d.worker_id, d.task_id, 1.0);
  EXPECT_EQ(executive.Report(unnamed).code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(checked.back(), d.action ? d.action->object_id : "");
  EXPECT_EQ(executive.history().size(), history);
  for (const TaskProgress& task : executive.Progress()) {
    if (task.task_id == d.task_id) {
      EXPECT_EQ(task.status, TaskStatus::kRunning) << "not done while its effect is not stored";
      EXPECT_FALSE(task.actual_end_s.has_value());
    }
  }
  // Sent again once the store works, it is taken.
  store_fails = false;
  EXPECT_TRUE(executive.Report(unnamed).ok());
  EXPECT_EQ(executive.history()[history].kind, ExecutionEventKind::kFinished);
}

TEST_F(BadReports, AReasonIsKeptOnOneLine) {
  const Dispatch& d = dispatches_.front();
  WorkerEvent refusal = Event(WorkerEventKind::kRefused, d.worker_id, d.task_id, 0.5);
  refusal.reason = "busy\nFINISHED task0 (forged line)\x1b[2J";
  ASSERT_TRUE(executive_->Report(refusal).ok());
  const auto refused = std::find_if(executive_->history().begin(), executive_->history().end(),
                                    [](const ExecutionEvent& e) { return e.kind == ExecutionEventKind::kRefused; });
  ASSERT_NE(refused, executive_->history().end());
  EXPECT_EQ(refused->detail, "busy\\x0aFINISHED task0 (forged line)\\x1b[2J");
}

TEST(VirtualClock, MovesOnlyForward) {
  VirtualClock clock;
  EXPECT_EQ(clock.AdvanceTo(1e308).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(clock.AdvanceTo(kMaxExecutionTime_s + 1.0).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(clock.AdvanceTo(2.5).ok());
  EXPECT_EQ(clock.AdvanceTo(1.0).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(clock.AdvanceTo(std::nan("")).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_DOUBLE_EQ(clock.NowS(), 2.5);
}

}  // namespace
}  // namespace tandem::execution
