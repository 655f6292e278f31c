#include "core/action/action_planner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "core/action/human_posture.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_world.h"
#include "core/collision/motion_validator.h"
#include "core/model/eigen_pose.h"
#include "core/robot/kinematics.h"
#include "tests/core/action/planning_fixtures.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action {
namespace {

using Clock = std::chrono::steady_clock;
using collision::testing::Robot;
using testing::Capped;
using testing::HumanReachingFor;
using testing::Options;
using testing::SlotOf;
using testing::WorldOf;

// One scene, its world and the robot's IK, shared by the tests of a binary (building a world is cheap, the
// scene's JSON is not).
struct Cell {
  explicit Cell(const std::string& scene_name) : scene(tandem::testing::ShippedScene(scene_name)), world(WorldOf(scene)), ik(Robot()) {}
  model::Scene scene;
  std::shared_ptr<const collision::CollisionWorld> world;
  robot::InverseKinematics ik;
};

const Cell& Mosaic50() {
  static const Cell* cell = new Cell("mosaic-50");
  return *cell;
}

ObjectSelector Blue() {
  ObjectSelector selector;
  selector.tags = {{"color", "blue"}};
  return selector;
}

// Everything a plan must satisfy whatever its strategy, for a blue cube.
void ExpectValidPlan(const Cell& cell, const ActionPlan& plan, const std::vector<double>& start,
                     const std::string& slot_label, const std::vector<collision::HumanCapsule>& human) {
  testing::ExpectValidPickAndPlace(cell.scene, cell.world, plan, start, slot_label, human, {{"color", "blue"}});
}

std::vector<double> Home() { return collision::testing::kHome; }

class EveryStrategy : public ::testing::TestWithParam<ActionStrategy> {};

TEST_P(EveryStrategy, PlansAValidPickAndPlaceAroundTheReachingHuman) {
  const Cell& cell = Mosaic50();
  ActionPlanningOptions options = Options(GetParam());
  options.human = HumanReachingFor(cell.scene, "E3");
  PathCache cache(cell.world);
  options.path_cache = &cache;
  auto plan = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), "B2", Home(), options, Capped());
  ASSERT_TRUE(plan.ok()) << plan.status();
  ExpectValidPlan(cell, *plan, Home(), "B2", options.human);
  EXPECT_GT(plan->cost_rad, 0.0);
  EXPECT_GT(plan->duration_s, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Strategies, EveryStrategy,
                         ::testing::Values(ActionStrategy::kMultiGoal, ActionStrategy::kSingleGoal,
                                           ActionStrategy::kPrecomputed, ActionStrategy::kLookahead),
                         [](const auto& test) { return std::string(ToString(test.param)); });

// The seeded problems the comparisons run on: slots spread over the mosaic, from home and from a place.
struct Problem {
  std::string slot;
  std::uint64_t seed;
};
const Problem kProblems[] = {{"B2", 1}, {"G4", 2}, {"J5", 3}};

TEST(ActionPlannerTest, MultiGoalIsNeverWorseThanSingleGoalOnSeededProblems) {
  const Cell& cell = Mosaic50();
  for (const Problem& p : kProblems) {
    auto multi = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), p.slot, Home(),
                            Options(ActionStrategy::kMultiGoal, p.seed), Capped());
    auto single = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), p.slot, Home(),
                             Options(ActionStrategy::kSingleGoal, p.seed), Capped());
    ASSERT_TRUE(multi.ok()) << multi.status();
    ASSERT_TRUE(single.ok()) << single.status();
    // Noise: both are anytime RRT* solutions stopped by convergence, not optima.
    EXPECT_LE(multi->cost_rad, single->cost_rad * 1.05) << p.slot << ": " << multi->cost_rad << " vs " << single->cost_rad;
  }
}

TEST(ActionPlannerTest, LookaheadIsNeverWorseThanGreedyMultiGoalOnSeededProblems) {
  const Cell& cell = Mosaic50();
  for (const Problem& p : kProblems) {
    auto greedy = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), p.slot, Home(),
                             Options(ActionStrategy::kMultiGoal, p.seed), Capped());
    auto lookahead = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), p.slot, Home(),
                                Options(ActionStrategy::kLookahead, p.seed), Capped());
    ASSERT_TRUE(greedy.ok()) << greedy.status();
    ASSERT_TRUE(lookahead.ok()) << lookahead.status();
    EXPECT_LE(lookahead->cost_rad, greedy->cost_rad * 1.05) << p.slot << ": " << lookahead->cost_rad << " vs "
                                                            << greedy->cost_rad;
  }
}

TEST(ActionPlannerTest, CancellationStopsWithin100MsInGoalGenerationAndPlanning) {
  const Cell& cell = Mosaic50();
  ActionPlanningOptions options = Options(ActionStrategy::kMultiGoal);
  options.movement_budget_s = 30.0;
  options.movement.convergence_fraction = 0.0;  // keep improving until stopped
  // Cancelled at a tenth, a third and two thirds of the time the whole call takes uncancelled: in goal
  // generation, and in the movements.
  const auto uncancelled_start = Clock::now();
  ASSERT_TRUE(PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), "J5", Home(), options, {}).ok());
  const double uncancelled_s = std::chrono::duration<double>(Clock::now() - uncancelled_start).count();
  int cancelled_calls = 0;
  for (const double fraction : {0.1, 0.33, 0.67}) {
    const double cancel_after_s = fraction * uncancelled_s;
    SCOPED_TRACE(cancel_after_s);
    const auto start = Clock::now();
    const auto cancel_at = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(cancel_after_s));
    // Whether the planner ever saw the cancellation: a plan finished between its last look and the cancel
    // time may still return after that time, but a planner that saw it must not return a plan.
    std::atomic<bool> saw_cancellation{false};
    Termination termination;
    termination.cancelled = [&] {
      const bool cancelled = Clock::now() >= cancel_at;
      if (cancelled) saw_cancellation = true;
      return cancelled;
    };
    auto plan = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), "J5", Home(), options, termination);
    const auto returned = Clock::now();
    if (plan.ok()) {
      EXPECT_FALSE(saw_cancellation) << "returned a plan after it saw the cancellation";
      continue;
    }
    ++cancelled_calls;
    EXPECT_EQ(plan.status().code(), absl::StatusCode::kCancelled) << plan.status();
    EXPECT_LT(std::chrono::duration<double>(returned - cancel_at).count(), 0.1);
  }
  EXPECT_GE(cancelled_calls, 2);
}

TEST(ActionPlannerTest, ConcurrentCallsOnDifferentScenesDoNotInterfere) {
  const Cell& large = Mosaic50();
  const Cell small("mosaic-16");
  absl::StatusOr<ActionPlan> in_large, in_small;
  std::thread first([&] {
    in_large = PlanAction(large.scene, large.world, large.ik, PickAndPlace(), Blue(), "B2", Home(),
                          Options(ActionStrategy::kMultiGoal, 5), Capped());
  });
  std::thread second([&] {
    in_small = PlanAction(small.scene, small.world, small.ik, PickAndPlace(), Blue(), "D3", Home(),
                          Options(ActionStrategy::kMultiGoal, 6), Capped());
  });
  first.join();
  second.join();
  ASSERT_TRUE(in_large.ok()) << in_large.status();
  ASSERT_TRUE(in_small.ok()) << in_small.status();
  // Each is a valid plan in its own scene: its own objects, its own slot, free of its own obstacles.
  ExpectValidPlan(large, *in_large, Home(), "B2", {});
  ExpectValidPlan(small, *in_small, Home(), "D3", {});
}

TEST(ActionPlannerTest, PrecomputedNeedsACacheAndLookaheadACandidate) {
  const Cell& cell = Mosaic50();
  ActionPlanningOptions options = Options(ActionStrategy::kPrecomputed);
  auto no_cache = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), "B2", Home(), options, Capped());
  EXPECT_EQ(no_cache.status().code(), absl::StatusCode::kInvalidArgument);
  options = Options(ActionStrategy::kLookahead);
  options.lookahead_goals = 0;
  auto no_candidate = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), "B2", Home(), options, Capped());
  EXPECT_EQ(no_candidate.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(no_candidate.status().message(), "lookahead_goals: 0 must be >= 1");
}

}  // namespace
}  // namespace tandem::action
