#include "core/motion/multi_goal_planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>

#include "core/collision/collision_checker.h"
#include "core/collision/collision_world.h"
#include "core/collision/motion_validator.h"
#include "tests/common/cancel_at_poll.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::motion {
namespace {

using collision::testing::Robot;
using collision::testing::SampledAcm;
using collision::testing::TcpDownAt;

// The cell's table and track plus a post on the table between the start and the goals, so that the
// straight joint-space line is blocked and the planner has to go over or around it.
std::shared_ptr<const collision::CollisionWorld> PostWorld() {
  static const std::shared_ptr<const collision::CollisionWorld> world = [] {
    model::Scene scene = collision::testing::Cell();
    scene.obstacles.push_back({"post", model::Box{{0.08, 0.08, 0.45}}, {{0.0, 0.45, 0.975}, {}}});
    auto created = collision::CollisionWorld::Create(Robot(), scene, SampledAcm());
    if (!created.ok()) throw std::runtime_error(std::string(created.status().message()));
    return *created;
  }();
  return world;
}

const std::vector<double>& Start() {
  static const std::vector<double> start = TcpDownAt({-0.3, 0.45, 0.95});
  return start;
}

// Goals right of the post: `n` tcp positions on a grid above the table, nearest to the start first.
std::vector<std::vector<double>> Goals(int n) {
  std::vector<std::vector<double>> goals;
  for (int i = 0; static_cast<int>(goals.size()) < n; ++i) {
    const double x = 0.25 + 0.05 * (i % 5);
    const double y = 0.35 + 0.05 * ((i / 5) % 5);
    const int layer = i / 25;
    const double z = 0.9 + 0.05 * layer;
    goals.push_back(TcpDownAt({x, y, z}));
  }
  return goals;
}

MovementPlanningOptions Seeded(std::uint64_t seed) {
  MovementPlanningOptions options;
  options.seed = seed;
  return options;
}

// The tests' termination: an iteration cap and a deadline that, on any machine, only a runaway search
// reaches, so that convergence or the cap (not a clock) ends each call and a seeded call repeats exactly.
Termination Capped(std::int64_t iterations = 20000) {
  Termination termination = Termination::After(60.0);
  termination.max_iterations = iterations;
  return termination;
}

// Weighted (1 rad per metre of track) straight-line distance, the planner's lower bound.
double Distance(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(sum);
}

// No margin, but the continuous check: a segment the planner's MotionValidator passes is free at every
// configuration, not only at the checked states (collision::SafetyMargin).
constexpr collision::SafetyMargin kSwept{.margin_m = 0.0, .sweep_allowance_m = 0.005};

// Every property a returned path must have, checked independently of the planner. The collision check is
// exact at a resolution finer than the planner's: it holds for paths planned with kSwept, and may fail by
// a graze between checked states for those planned without it.
void ExpectValidPath(const MovementResult& result, const std::vector<double>& start,
                     const std::vector<std::vector<double>>& goals) {
  ASSERT_EQ(result.status, MovementStatus::kExactSolution);
  ASSERT_GE(result.waypoints.size(), 2u);
  EXPECT_EQ(result.waypoints.front(), start);
  ASSERT_GE(result.goal_index, 0);
  ASSERT_LT(result.goal_index, static_cast<int>(goals.size()));
  EXPECT_EQ(result.waypoints.back(), goals[result.goal_index]);  // exactly, not within a tolerance
  collision::CollisionChecker checker(PostWorld());
  collision::MotionValidator fine(checker, {.resolution = 0.005, .prismatic_weight = 1.0});
  double cost = 0;
  for (size_t i = 0; i < result.waypoints.size(); ++i) {
    const std::vector<double>& q = result.waypoints[i];
    for (int j = 0; j < Robot().num_joints(); ++j) {
      EXPECT_GE(q[j], Robot().joints()[j].limits.lower) << "waypoint " << i << " joint " << j;
      EXPECT_LE(q[j], Robot().joints()[j].limits.upper) << "waypoint " << i << " joint " << j;
    }
    if (i == 0) continue;
    EXPECT_TRUE(fine.Check(result.waypoints[i - 1], q).valid) << "segment " << i - 1 << " -> " << i;
    cost += Distance(result.waypoints[i - 1], q);
  }
  EXPECT_NEAR(result.cost, cost, 1e-9);
  EXPECT_GE(result.cost, Distance(start, goals[result.goal_index]) - 1e-9);
}

TEST(MultiGoalPlannerTest, SingleGoalPathIsValidAndAvoidsThePost) {
  collision::CollisionChecker checker(PostWorld(), kSwept);
  const std::vector<std::vector<double>> goals = Goals(1);
  // The straight line is blocked, so the planner really had to search.
  collision::MotionValidator straight(checker);
  ASSERT_FALSE(straight.Check(Start(), goals[0]).valid);

  const auto result = PlanToGoalSet(checker, Start(), goals, Seeded(1), Capped());
  ASSERT_TRUE(result.ok()) << result.status();
  ExpectValidPath(*result, Start(), goals);
  EXPECT_GT(result->waypoints.size(), 2u);
  EXPECT_GT(result->iterations, 0);
}

TEST(MultiGoalPlannerTest, ASearchPrintsNoneOfOmplsInfoLines) {
  collision::CollisionChecker checker(PostWorld(), kSwept);
  // Two searches: the second restarts OMPL's seed sequence after seeds were drawn, which OMPL reports as
  // an error that does not apply here.
  ::testing::internal::CaptureStderr();
  ::testing::internal::CaptureStdout();
  const auto first = PlanToGoalSet(checker, Start(), Goals(1), Seeded(1), Capped());
  const auto second = PlanToGoalSet(checker, Start(), Goals(1), Seeded(2), Capped());
  const std::string out = ::testing::internal::GetCapturedStdout();
  const std::string err = ::testing::internal::GetCapturedStderr();
  ASSERT_TRUE(first.ok() && second.ok());
  ASSERT_GT(first->iterations, 0);  // RRT* ran, and would have said so at OMPL's info level
  EXPECT_EQ(out + err, "");
}

TEST(MultiGoalPlannerTest, MultiGoalPathReachesOneGoalExactly) {
  collision::CollisionChecker checker(PostWorld(), kSwept);
  const std::vector<std::vector<double>> goals = Goals(10);
  const auto result = PlanToGoalSet(checker, Start(), goals, Seeded(2), Capped());
  ASSERT_TRUE(result.ok()) << result.status();
  ExpectValidPath(*result, Start(), goals);
  EXPECT_EQ(result->goals_considered, 10);
}

TEST(MultiGoalPlannerTest, GoalSetIsNeverWorseThanTheNearestGoalAlone) {
  collision::CollisionChecker checker(PostWorld());
  const std::vector<std::vector<double>> goals = Goals(10);
  int nearest = 0;
  for (int g = 1; g < static_cast<int>(goals.size()); ++g) {
    if (Distance(Start(), goals[g]) < Distance(Start(), goals[nearest])) nearest = g;
  }
  for (std::uint64_t seed : {3u, 4u, 5u}) {
    const auto single = PlanToGoalSet(checker, Start(), {goals[nearest]}, Seeded(seed), Capped());
    const auto multi = PlanToGoalSet(checker, Start(), goals, Seeded(seed), Capped());
    ASSERT_TRUE(single.ok() && multi.ok());
    ASSERT_EQ(single->status, MovementStatus::kExactSolution) << "seed " << seed;
    ASSERT_EQ(multi->status, MovementStatus::kExactSolution) << "seed " << seed;
    // Its first search is the nearest goal's own, same seed and cap: never worse, not only on average.
    EXPECT_LE(multi->cost, single->cost + 1e-9) << "seed " << seed;
  }
}

MovementPlanningOptions Feasible(std::uint64_t seed) {
  MovementPlanningOptions options = Seeded(seed);
  options.search = SearchKind::kFeasible;
  return options;
}

TEST(MultiGoalPlannerTest, FeasibleSearchFindsAValidWayAroundThePostAndRepeatsWithItsSeed) {
  collision::CollisionChecker checker(PostWorld(), kSwept);
  for (const int n : {1, 10}) {
    const std::vector<std::vector<double>> goals = Goals(n);
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      SCOPED_TRACE(::testing::Message() << n << " goals, seed " << seed);
      const auto first = PlanToGoalSet(checker, Start(), goals, Feasible(seed), Capped());
      const auto second = PlanToGoalSet(checker, Start(), goals, Feasible(seed), Capped());
      ASSERT_TRUE(first.ok() && second.ok());
      ASSERT_EQ(first->status, MovementStatus::kExactSolution);
      ExpectValidPath(*first, Start(), goals);
      EXPECT_GT(first->waypoints.size(), 2u);  // around the post, not the blocked straight line
      EXPECT_GT(first->iterations, 0);
      EXPECT_FALSE(first->cut_short);
      EXPECT_EQ(first->waypoints, second->waypoints);
      EXPECT_EQ(first->iterations, second->iterations);
    }
  }
}

TEST(MultiGoalPlannerTest, FeasibleSearchHonoursTheCapAndTheCancellation) {
  collision::CollisionChecker checker(PostWorld());
  // Two extensions cannot get around the post: the cap ends the search, which says so.
  const auto capped = PlanToGoalSet(checker, Start(), Goals(1), Feasible(1), Capped(2));
  ASSERT_TRUE(capped.ok());
  EXPECT_EQ(capped->status, MovementStatus::kTimeout);
  EXPECT_TRUE(capped->cut_short);
  EXPECT_LE(capped->iterations, 3);
  Termination cancelled = Capped();
  cancelled.cancelled = [] { return true; };
  const auto at_once = PlanToGoalSet(checker, Start(), Goals(1), Feasible(1), cancelled);
  ASSERT_TRUE(at_once.ok());
  EXPECT_EQ(at_once->status, MovementStatus::kCancelled);
  EXPECT_TRUE(at_once->waypoints.empty());
}

TEST(MultiGoalPlannerTest, SameSeedGivesTheSamePath) {
  collision::CollisionChecker checker(PostWorld());
  const std::vector<std::vector<double>> goals = Goals(5);
  // Convergence or the cap ends the search, never a clock; a plan with another seed in between must not
  // disturb the sequence.
  MovementPlanningOptions options = Seeded(7);
  const auto first = PlanToGoalSet(checker, Start(), goals, options, Capped());
  ASSERT_TRUE(PlanToGoalSet(checker, Start(), goals, Seeded(8), Capped()).ok());
  const auto second = PlanToGoalSet(checker, Start(), goals, options, Capped());
  ASSERT_TRUE(first.ok() && second.ok());
  ASSERT_EQ(first->status, MovementStatus::kExactSolution);
  EXPECT_EQ(first->iterations, second->iterations);
  EXPECT_EQ(first->waypoints, second->waypoints);
  EXPECT_EQ(first->goal_index, second->goal_index);
}

TEST(MultiGoalPlannerTest, StartInCollisionOrOutsideTheLimitsIsInvalid) {
  collision::CollisionChecker checker(PostWorld());
  const std::vector<double> in_table = TcpDownAt({0.3, 0.5, 0.70});
  ASSERT_FALSE(checker.IsValid(in_table));
  auto result = PlanToGoalSet(checker, in_table, Goals(1), Seeded(1), Capped());
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->status, MovementStatus::kInvalidStart);
  EXPECT_TRUE(result->waypoints.empty());

  std::vector<double> beyond = Start();
  beyond[0] = 0.8;  // the track ends at 0.75 m
  result = PlanToGoalSet(checker, beyond, Goals(1), Seeded(1), Capped());
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->status, MovementStatus::kInvalidStart);
}

TEST(MultiGoalPlannerTest, AllGoalsInCollisionIsNoValidGoal) {
  collision::CollisionChecker checker(PostWorld());
  const std::vector<std::vector<double>> goals = {TcpDownAt({0.3, 0.5, 0.70}), TcpDownAt({0.0, 0.45, 0.95}),
                                                  TcpDownAt({-0.2, 0.5, 0.70})};
  for (const std::vector<double>& goal : goals) ASSERT_FALSE(checker.IsValid(goal));
  const auto result = PlanToGoalSet(checker, Start(), goals, Seeded(1), Capped());
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->status, MovementStatus::kNoValidGoal);
  EXPECT_EQ(result->goals_considered, 0);
}

TEST(MultiGoalPlannerTest, GoalsThatCannotBeatTheCostBoundArePruned) {
  collision::CollisionChecker checker(PostWorld());
  const std::vector<std::vector<double>> goals = Goals(10);
  MovementPlanningOptions options = Seeded(1);
  options.cost_bound = 1e-3;  // below every straight-line distance
  auto result = PlanToGoalSet(checker, Start(), goals, options, Capped());
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->status, MovementStatus::kNoValidGoal);
  options.cost_bound.reset();
  options.max_goals = 3;
  result = PlanToGoalSet(checker, Start(), goals, options, Capped());
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->goals_considered, 3);
}

TEST(MultiGoalPlannerTest, ACancellationEndsTheSearchAtThePollThatSeesIt) {
  collision::CollisionChecker checker(PostWorld());
  MovementPlanningOptions options = Seeded(1);
  options.convergence_fraction = 0.0;  // never converged: only the cancellation ends it
  options.convergence_iterations = 1 << 30;
  for (const std::int64_t at : {1, 2, 50, 500}) {
    SCOPED_TRACE(::testing::Message() << "cancelled at poll " << at);
    tandem::testing::CancelAtPoll cancel(at);
    Termination termination = Capped(1 << 30);
    termination.cancelled = cancel.Callback();
    const auto result = PlanToGoalSet(checker, Start(), Goals(100), options, termination);
    ASSERT_TRUE(result.ok());
    EXPECT_EQ(result->status, MovementStatus::kCancelled);
    EXPECT_TRUE(result->waypoints.empty());
    // The search polls once per iteration (the straight-segment checks once per goal): none ran past it.
    EXPECT_LT(result->iterations, at);
    EXPECT_EQ(cancel.polls(), at) << "polled on after it saw the cancellation";
  }
}

TEST(MultiGoalPlannerTest, ADeadlineThatHasPassedEndsTheSearchBeforeItsFirstIteration) {
  collision::CollisionChecker checker(PostWorld(), kSwept);
  Termination passed;
  passed.deadline = Termination::Clock::now() - std::chrono::seconds(1);
  const auto result = PlanToGoalSet(checker, Start(), Goals(10), Seeded(1), passed);
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->status, MovementStatus::kTimeout);
  EXPECT_TRUE(result->waypoints.empty());
  EXPECT_EQ(result->iterations, 0);
}

TEST(MultiGoalPlannerTest, TinyBudgetTimesOutOrReturnsAValidPath) {
  collision::CollisionChecker checker(PostWorld(), kSwept);
  const std::vector<std::vector<double>> goals = Goals(10);
  const auto result = PlanToGoalSet(checker, Start(), goals, Seeded(1), Termination::After(1e-4));
  ASSERT_TRUE(result.ok());
  if (result->status == MovementStatus::kExactSolution) {
    ExpectValidPath(*result, Start(), goals);
  } else {
    EXPECT_EQ(result->status, MovementStatus::kTimeout);
    EXPECT_TRUE(result->waypoints.empty());
  }
}

TEST(MultiGoalPlannerTest, GoalAtTheStartIsAZeroCostPath) {
  collision::CollisionChecker checker(PostWorld(), kSwept);
  const auto result = PlanToGoalSet(checker, Start(), {Goals(1)[0], Start()}, Seeded(1), Capped());
  ASSERT_TRUE(result.ok());
  ExpectValidPath(*result, Start(), {Goals(1)[0], Start()});
  EXPECT_EQ(result->goal_index, 1);
  EXPECT_EQ(result->cost, 0.0);
}

TEST(MultiGoalPlannerTest, ASearchEndedByTheCapIsCutShortAndAFinishedOneIsNot) {
  collision::CollisionChecker checker(PostWorld());
  const std::vector<std::vector<double>> goals = Goals(10);
  // Five iterations find no way around the post: whatever comes back, the caller must know it is not
  // what the goal set allows.
  const auto capped = PlanToGoalSet(checker, Start(), goals, Seeded(1), Capped(5));
  ASSERT_TRUE(capped.ok()) << capped.status();
  EXPECT_TRUE(capped->cut_short);
  EXPECT_NE(capped->status, MovementStatus::kExactSolution);  // no straight line to any goal either
  // A goal at the start is a finished search: nothing can beat a zero-cost path.
  const auto finished = PlanToGoalSet(checker, Start(), {goals[0], Start()}, Seeded(1), Capped(5));
  ASSERT_TRUE(finished.ok()) << finished.status();
  EXPECT_EQ(finished->status, MovementStatus::kExactSolution);
  EXPECT_FALSE(finished->cut_short);
}

TEST(MultiGoalPlannerTest, MalformedInputsAreErrors) {
  collision::CollisionChecker checker(PostWorld());
  const std::vector<double> short_start = {0, 0, 0};
  EXPECT_EQ(PlanToGoalSet(checker, short_start, Goals(1), {}, Capped()).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(PlanToGoalSet(checker, Start(), {}, {}, Capped()).status().code(), absl::StatusCode::kInvalidArgument);
  std::vector<double> nan_goal = Start();
  nan_goal[3] = std::nan("");
  EXPECT_THAT(PlanToGoalSet(checker, Start(), {nan_goal}, {}, Capped()).status().message(), ::testing::HasSubstr("goals[0][3]"));
  MovementPlanningOptions options;
  options.convergence_fraction = 1.0;
  EXPECT_THAT(PlanToGoalSet(checker, Start(), Goals(1), options, Capped()).status().message(),
              ::testing::HasSubstr("convergence_fraction"));
}

// Not a pass/fail property: prints typical planning time and cost for 1, 10 and 100 goals.
TEST(MultiGoalPlannerTest, ReportsTimeAndCostByGoalCount) {
  collision::CollisionChecker checker(PostWorld());
  for (int n : {1, 10, 100}) {
    const std::vector<std::vector<double>> goals = Goals(n);
    for (std::uint64_t seed : {1u, 2u}) {
      const auto result = PlanToGoalSet(checker, Start(), goals, Seeded(seed), Capped());
      ASSERT_TRUE(result.ok());
      std::printf("goals %3d seed %d: %s time %.3f s cost %.3f rad iterations %d goal %d waypoints %zu\n", n,
                  static_cast<int>(seed), std::string(ToString(result->status)).c_str(), result->planning_time_s,
                  result->cost, result->iterations, result->goal_index, result->waypoints.size());
      EXPECT_EQ(result->status, MovementStatus::kExactSolution);
    }
  }
}

}  // namespace
}  // namespace tandem::motion
