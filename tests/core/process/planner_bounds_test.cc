// What PlanProcess promises, against an independent exhaustive optimum on seeded random small models
// (2-4 workers, 3-9 tasks, precedences between tasks and targets, synergy, tight horizons): every plan is
// guaranteed (the plan checker, dynamic controllability included), no lower bound is above the optimum,
// a complete search is the optimum, and no strategy calls a feasible model infeasible. Every run stops on
// a node cap, so machine load cannot change the outcome.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <string>

#include "core/model/process_bounds.h"
#include "core/process/plan_checker.h"
#include "core/process/process_planner.h"
#include "tests/common/strategies.h"

namespace tandem::process {
namespace {

using ::testing::HasSubstr;

constexpr int kModels = 300;
constexpr std::int64_t kNodeCap = 20000;
constexpr double kTolerance = 1e-6;

// Multiples of 0.5 s, so that sums of durations are exact and ties are ties.
double HalfSeconds(std::mt19937_64& random, int low, int high) {
  return 0.5 * std::uniform_int_distribution<int>(low, high)(random);
}

bool Chance(std::mt19937_64& random, double p) { return std::bernoulli_distribution(p)(random); }

// A model without a horizon; the caller sets one.
model::ProcessModel RandomModel(std::uint64_t seed) {
  std::mt19937_64 random(seed);
  model::ProcessModel m;
  m.name = "random-" + std::to_string(seed);
  const int workers = std::uniform_int_distribution<int>(2, 4)(random);
  for (int w = 0; w < workers; ++w) {
    const bool robot = w == 0 || (w > 1 && Chance(random, 0.5));
    m.workers.push_back({(robot ? "robot" : "human") + std::to_string(w),
                         robot ? model::WorkerKind::kRobot : model::WorkerKind::kHuman,
                         model::Controllability::kUnspecified});
  }
  const int tasks = std::uniform_int_distribution<int>(3, 9)(random);
  for (int t = 0; t < tasks; ++t) {
    model::Task task;
    task.id = "task" + std::to_string(t);
    for (int w = 0; w < workers; ++w) {
      if (!Chance(random, 0.6) && !(w == workers - 1 && task.durations.empty())) continue;
      const double nominal = HalfSeconds(random, 2, 20);
      const double delta = std::min(nominal, HalfSeconds(random, 0, 4));
      task.durations.push_back({m.workers[w].id, nominal, delta});
    }
    m.tasks.push_back(std::move(task));
  }
  // Targets hold consecutive tasks, and every precedence points forward: the model is acyclic.
  const int targets = std::uniform_int_distribution<int>(1, std::min(3, tasks))(random);
  for (int g = 0; g < targets; ++g) {
    model::Target target{"target" + std::to_string(g), {}};
    for (int t = g * tasks / targets; t < (g + 1) * tasks / targets; ++t) target.task_ids.push_back(m.tasks[t].id);
    m.targets.push_back(std::move(target));
  }
  for (int a = 0; a < tasks; ++a) {
    for (int b = a + 1; b < tasks; ++b) {
      if (Chance(random, 0.12)) m.precedences.push_back({m.tasks[a].id, m.tasks[b].id, HalfSeconds(random, 0, 2)});
    }
  }
  for (int a = 0; a + 1 < targets; ++a) {
    if (Chance(random, 0.3)) m.precedences.push_back({m.targets[a].id, m.targets[a + 1].id, HalfSeconds(random, 0, 2)});
  }
  for (const model::Task& r : m.tasks) {
    for (const model::Task& h : m.tasks) {
      if (&r != &h && Chance(random, 0.15)) m.synergy.push_back({r.id, h.id, HalfSeconds(random, 1, 6)});
    }
  }
  return m;
}

// No horizon for a quarter of the models; otherwise one around the unconstrained optimum, from well
// below what the workers' longest durations need (infeasible) to comfortably above.
void SetHorizon(model::ProcessModel& m, std::uint64_t seed) {
  std::mt19937_64 random(seed * 7919 + 1);
  if (Chance(random, 0.25)) return;
  const double free_optimum = *model::ExhaustiveMakespanOptimum(m);
  m.max_process_time_s = std::round(free_optimum * std::uniform_real_distribution<double>(0.9, 1.7)(random) * 2.0) / 2.0;
}

struct Tally {
  int feasible = 0;
  int infeasible = 0;
  int plans = 0;
  int complete = 0;
  int proven_infeasible = 0;
};

using tandem::testing::Searching;

class EveryStrategyOnRandomModels : public ::testing::TestWithParam<ProcessPlanningOptions> {};

TEST_P(EveryStrategyOnRandomModels, BoundsAreHonestAndCompleteSearchesOptimal) {
  const ProcessPlanningOptions strategy = GetParam();
  const bool fixed = strategy.fixed_durations;
  Tally tally;
  for (std::uint64_t seed = 1; seed <= kModels; ++seed) {
    model::ProcessModel m = RandomModel(seed);
    SetHorizon(m, seed);
    SCOPED_TRACE(m.name + " horizon " + std::to_string(m.max_process_time_s));
    const absl::StatusOr<double> optimum = model::ExhaustiveMakespanOptimum(m, fixed);
    ASSERT_TRUE(optimum.ok() || optimum.status().code() == absl::StatusCode::kFailedPrecondition) << optimum.status();

    ProcessPlanningOptions options = strategy;
    options.seed = seed;
    Termination termination;
    termination.max_iterations = kNodeCap;
    const absl::StatusOr<ProcessPlanningResult> result = PlanProcess(m, options, termination);

    if (!optimum.ok()) {
      ++tally.infeasible;
      // No plan exists: none may be returned; the cap may end the search before it proves that.
      EXPECT_THAT(result.status().code(), ::testing::AnyOf(absl::StatusCode::kFailedPrecondition,
                                                           absl::StatusCode::kDeadlineExceeded))
          << result.status();
      tally.proven_infeasible += result.status().code() == absl::StatusCode::kFailedPrecondition;
      continue;
    }
    ++tally.feasible;
    // A plan exists: the planner never calls the model infeasible; only the cap may leave it without one.
    EXPECT_THAT(result.status().code(), ::testing::AnyOf(absl::StatusCode::kOk, absl::StatusCode::kDeadlineExceeded))
        << result.status() << " (optimum " << *optimum << ")";
    if (!result.ok()) continue;
    ++tally.plans;
    EXPECT_TRUE(CheckPlan(m, result->plan, fixed).ok()) << CheckPlan(m, result->plan, fixed);
    EXPECT_GE(result->plan.makespan_s, *optimum - kTolerance);
    EXPECT_LE(result->lower_bound_s, *optimum + kTolerance) << "makespan " << result->plan.makespan_s;
    if (result->search_complete) {
      ++tally.complete;
      EXPECT_NEAR(result->plan.makespan_s, *optimum, kTolerance);
    }
  }
  const int optimizing = strategy.strategy == timeline::Strategy::kFeasible || fixed ? 0 : 1;
  std::printf("%d feasible models: %d plans, %d proven optimal; %d infeasible, %d proven so\n", tally.feasible,
              tally.plans, tally.complete, tally.infeasible, tally.proven_infeasible);
  // The family exercises both sides, and the cap is no excuse on models this small.
  EXPECT_GE(tally.feasible, kModels / 2);
  EXPECT_GE(tally.infeasible, kModels / 20);
  EXPECT_GE(tally.plans, tally.feasible * 95 / 100);
  EXPECT_GE(tally.complete, optimizing * tally.feasible * 80 / 100);
}

INSTANTIATE_TEST_SUITE_P(Strategies, EveryStrategyOnRandomModels,
                         ::testing::Values(Searching(timeline::Strategy::kOptimized), Searching(timeline::Strategy::kDepthFirst),
                                           Searching(timeline::Strategy::kHrBalancing),
                                           Searching(timeline::Strategy::kWeightedAStar),
                                           Searching(timeline::Strategy::kFeasible),
                                           Searching(timeline::Strategy::kDepthFirst, /*fixed_durations=*/true)));

// One human task of 10 +/- 2.5 s and one robot task: a plan within 10.5 s would promise the human's task
// 10.5 s where it may take 12.5 s.
model::ProcessModel HumanTaskAndRobotTask(double horizon) {
  model::ProcessModel m;
  m.workers = {{"robot", model::WorkerKind::kRobot, {}}, {"human", model::WorkerKind::kHuman, {}}};
  m.tasks = {{"assemble", {{"human", 10.0, 2.5}}}, {"fetch", {{"robot", 4.0, 0.5}}}};
  m.targets = {{"product", {"assemble", "fetch"}}};
  m.max_process_time_s = horizon;
  return m;
}

Termination NodeCap() {
  Termination termination;
  termination.max_iterations = kNodeCap;
  return termination;
}

TEST(Controllability, AHorizonThatWouldSqueezeAHumanBoundIsRefusedNamingTheTask) {
  const auto result = PlanProcess(HumanTaskAndRobotTask(10.5), {}, NodeCap());
  EXPECT_EQ(result.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("task assemble (human 10 +/- 2.5 s)"));
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("max_process_time_s 10.5"));
}

TEST(Controllability, AHorizonThatFitsTheLongestDurationsIsPlannedUnsqueezed) {
  for (timeline::Strategy strategy : {timeline::Strategy::kOptimized, timeline::Strategy::kDepthFirst,
                                      timeline::Strategy::kHrBalancing, timeline::Strategy::kFeasible}) {
    ProcessPlanningOptions options;
    options.strategy = strategy;
    const model::ProcessModel m = HumanTaskAndRobotTask(12.5);
    const auto result = PlanProcess(m, options, NodeCap());
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_TRUE(CheckPlan(m, result->plan).ok()) << CheckPlan(m, result->plan);
    for (const auto& timeline : result->plan.timelines) {
      if (timeline.worker_id != "human") continue;
      ASSERT_EQ(timeline.tokens.size(), 1u);
      EXPECT_DOUBLE_EQ(timeline.tokens[0].duration.lower_s, 7.5);
      EXPECT_DOUBLE_EQ(timeline.tokens[0].duration.upper_s, 12.5);
    }
  }
}

// Two human-only tasks of 5 +/- 2.5 s: each fits any horizon of 7.5 s, both in sequence need 15 s. Within
// 13 s no single duration is squeezed by the network, yet no dispatcher can guarantee both.
model::ProcessModel TwoHumanTasks(double horizon) {
  model::ProcessModel m;
  m.workers = {{"robot", model::WorkerKind::kRobot, {}}, {"human", model::WorkerKind::kHuman, {}}};
  m.tasks = {{"first", {{"human", 5.0, 2.5}}}, {"second", {{"human", 5.0, 2.5}}}, {"other", {{"robot", 3.0, 0.0}}}};
  m.targets = {{"product", {"first", "second", "other"}}};
  m.max_process_time_s = horizon;
  return m;
}

TEST(Controllability, APlanThatNoDispatcherCanKeepIsNeverReturned) {
  for (timeline::Strategy strategy : {timeline::Strategy::kOptimized, timeline::Strategy::kDepthFirst,
                                      timeline::Strategy::kHrBalancing, timeline::Strategy::kWeightedAStar,
                                      timeline::Strategy::kFeasible}) {
    ProcessPlanningOptions options;
    options.strategy = strategy;
    const auto result = PlanProcess(TwoHumanTasks(13.0), options, NodeCap());
    EXPECT_EQ(result.status().code(), absl::StatusCode::kFailedPrecondition);
    EXPECT_THAT(std::string(result.status().message()), HasSubstr("can guarantee"));
  }
}

TEST(Controllability, TightButFeasibleHorizonIsPlannedAndProvenOptimal) {
  const model::ProcessModel m = TwoHumanTasks(15.0);
  const auto result = PlanProcess(m, {}, NodeCap());
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(CheckPlan(m, result->plan).ok()) << CheckPlan(m, result->plan);
  EXPECT_TRUE(result->search_complete);
  EXPECT_DOUBLE_EQ(result->plan.makespan_s, 10.0);
  EXPECT_DOUBLE_EQ(result->lower_bound_s, 10.0);
}


// The workers' sequences of task ids.
std::map<std::string, std::vector<std::string>> Sequences(const model::ProcessPlan& plan) {
  std::map<std::string, std::vector<std::string>> sequences;
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id.empty()) continue;
    for (const auto& token : timeline.tokens) sequences[timeline.worker_id].push_back(token.value);
  }
  return sequences;
}

TEST(WarmStart, TheSearchStartsFromTheHintAndNeverEndsWorse) {
  int differ_without_hint = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    model::ProcessModel m = RandomModel(seed);
    SCOPED_TRACE(m.name);
    ProcessPlanningOptions random;
    random.strategy = timeline::Strategy::kFeasible;
    random.seed = seed;
    auto hint = PlanProcess(m, random, NodeCap());
    ASSERT_TRUE(hint.ok()) << hint.status();

    // Any plan is good enough: the search keeps the warm start itself.
    ProcessPlanningOptions accept_any;
    accept_any.stop_gap = 100.0;
    auto unhinted = PlanProcess(m, accept_any, NodeCap());
    accept_any.warm_start = hint->plan;
    auto hinted = PlanProcess(m, accept_any, NodeCap());
    ASSERT_TRUE(hinted.ok() && unhinted.ok());
    EXPECT_EQ(Sequences(hinted->plan), Sequences(hint->plan));
    differ_without_hint += Sequences(unhinted->plan) != Sequences(hint->plan);

    // Optimizing from it never ends worse than it, and its bounds stay honest.
    const double optimum = *model::ExhaustiveMakespanOptimum(m);
    EXPECT_LE(hinted->lower_bound_s, optimum + kTolerance);
    for (double gap : {0.0, 0.05}) {
      ProcessPlanningOptions optimize;
      optimize.stop_gap = gap;
      optimize.warm_start = hint->plan;
      auto improved = PlanProcess(m, optimize, NodeCap());
      ASSERT_TRUE(improved.ok());
      EXPECT_LE(improved->plan.makespan_s, hint->plan.makespan_s + kTolerance);
      EXPECT_LE(improved->lower_bound_s, optimum + kTolerance) << "gap " << gap;
      EXPECT_LE(improved->plan.makespan_s, optimum * (1.0 + gap) + kTolerance) << "gap " << gap;
      EXPECT_TRUE(CheckPlan(m, improved->plan).ok());
    }
  }
  EXPECT_GT(differ_without_hint, 10) << "the hint must be what makes the difference";
}

TEST(WarmStart, ABaselineThatStopsAtItsFirstPlanReturnsTheWarmStartItselfNotABetterPlan) {
  int a_better_plan_existed = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    model::ProcessModel m = RandomModel(seed);
    SCOPED_TRACE(m.name);
    ProcessPlanningOptions feasible;
    feasible.strategy = timeline::Strategy::kFeasible;
    feasible.seed = seed;
    auto first = PlanProcess(m, feasible, NodeCap());
    ASSERT_TRUE(first.ok()) << first.status();
    // Replanned as FEASIBLE replans in execution: from the plan it is executing, with another seed.
    feasible.seed = seed + 1000;
    feasible.warm_start = first->plan;
    auto repaired = PlanProcess(m, feasible, NodeCap());
    ASSERT_TRUE(repaired.ok()) << repaired.status();
    EXPECT_EQ(Sequences(repaired->plan), Sequences(first->plan));
    EXPECT_NEAR(repaired->plan.makespan_s, first->plan.makespan_s, kTolerance);
    a_better_plan_existed += *model::ExhaustiveMakespanOptimum(m) < first->plan.makespan_s - kTolerance;
  }
  EXPECT_GT(a_better_plan_existed, 10) << "the warm starts must leave room to improve, or the test shows nothing";
}

}  // namespace
}  // namespace tandem::process
