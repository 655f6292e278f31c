#include "core/action/action_planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/action/human_posture.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_world.h"
#include "core/collision/motion_validator.h"
#include "core/model/eigen_pose.h"
#include "core/robot/kinematics.h"
#include "tests/common/cancel_at_poll.h"
#include "tests/core/action/planning_fixtures.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::action {
namespace {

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

TEST(ActionPlannerTest, ACancellationEndsTheCallAtThePollThatSeesItInGoalGenerationAndPlanning) {
  const Cell& cell = Mosaic50();
  ActionPlanningOptions options = Options(ActionStrategy::kMultiGoal);
  options.movement.convergence_fraction = 0.0;  // every movement runs to the cap
  tandem::testing::CancelAtPoll never;
  Termination uncancelled = Capped();
  uncancelled.cancelled = never.Callback();
  ASSERT_TRUE(
      PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), "J5", Home(), options, uncancelled).ok());
  // Cancelled at the first poll, at a third and at two thirds of them (goal generation takes most of the
  // polls), and at each of the last eight (the movements: straight segments, which poll once each).
  std::vector<std::int64_t> cancel_at = {1, never.polls() / 3, 2 * never.polls() / 3};
  for (std::int64_t at = std::max<std::int64_t>(1, never.polls() - 7); at <= never.polls(); ++at)
    cancel_at.push_back(at);
  for (const std::int64_t at : cancel_at) {
    tandem::testing::CancelAtPoll cancel(at);
    SCOPED_TRACE(::testing::Message() << "cancelled at poll " << at << " of " << never.polls());
    Termination termination = Capped();
    termination.cancelled = cancel.Callback();
    auto plan = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), "J5", Home(), options, termination);
    EXPECT_EQ(plan.status().code(), absl::StatusCode::kCancelled) << plan.status();
    EXPECT_EQ(cancel.polls(), cancel.at()) << "polled on after it saw the cancellation";
  }
  // The last poll is the movements' (the case covers them), and is seen there.
  tandem::testing::CancelAtPoll last(never.polls());
  Termination termination = Capped();
  termination.cancelled = last.Callback();
  auto plan = PlanAction(cell.scene, cell.world, cell.ik, PickAndPlace(), Blue(), "J5", Home(), options, termination);
  EXPECT_THAT(std::string(plan.status().message()), ::testing::HasSubstr("after movement")) << plan.status();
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
