// The process planner end to end on the core: every strategy's plan passes the independent plan checker,
// the optimized plans of mosaic-4 and mosaic-9 match the exhaustive optimum, and bad models are named.

#include "core/process/process_planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>

#include "core/model/process_bounds.h"
#include "core/process/mosaic_model.h"
#include "core/process/movement_level.h"
#include "core/process/plan_checker.h"
#include "core/process/plan_network.h"
#include "tests/common/shipped_scenes.h"
#include "tests/common/strategies.h"
#include "tests/common/value_of.h"

namespace tandem::process {
namespace {

using ::testing::HasSubstr;

using tandem::testing::ShippedScene;

// A stand-in for the robot's geometric estimate: gripper times plus the tool's straight path from the
// cube to the slot and back at 0.25 m/s. The mosaic tests need plausible, position-dependent durations.
double CartesianRobotDuration(const model::Object& cube, const model::Slot& slot) {
  const auto& a = cube.pose.position;
  const auto& b = slot.pose.position;
  const double d = std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y));
  return 3.0 + 2.0 * d / 0.25;
}

model::ProcessModel MosaicModel(const std::string& scene_name) {
  const model::Scene scene = ShippedScene(scene_name);
  MosaicModelOptions options;
  options.robot_duration = CartesianRobotDuration;
  options.human_duration = HumanReachDuration(scene.human);
  return ValueOf(BuildMosaicModel(scene, options), "BuildMosaicModel");
}

// A cap on the nodes the search expands, never on its wall time: a slow (sanitized, loaded) machine reaches
// the same plans as a fast one. These searches end long before it (complete, or at their first plan).
Termination NodeCap(std::int64_t nodes = 200000) {
  Termination termination;
  termination.max_iterations = nodes;
  return termination;
}

int CountTasks(const model::ProcessPlan& plan, const std::string& worker) {
  for (const auto& timeline : plan.timelines) {
    if (timeline.worker_id == worker) return static_cast<int>(timeline.tokens.size());
  }
  return 0;
}

using tandem::testing::Searching;

class EveryStrategy : public ::testing::TestWithParam<ProcessPlanningOptions> {};

TEST_P(EveryStrategy, PlansOfEveryMosaicPassThePlanChecker) {
  for (const char* scene : {"mosaic-4", "mosaic-9", "mosaic-16"}) {
    SCOPED_TRACE(scene);
    const model::ProcessModel process = MosaicModel(scene);
    ProcessPlanningOptions options = GetParam();
    options.seed = 7;
    auto result = PlanProcess(process, options, NodeCap());
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_TRUE(CheckPlan(process, result->plan, GetParam().fixed_durations).ok())
        << CheckPlan(process, result->plan, GetParam().fixed_durations);
    EXPECT_GE(result->plan.makespan_s, result->lower_bound_s - 1e-9);
    EXPECT_EQ(CountTasks(result->plan, "robot") + CountTasks(result->plan, "human"),
              static_cast<int>(process.tasks.size()));
  }
}

INSTANTIATE_TEST_SUITE_P(Strategies, EveryStrategy,
                         ::testing::Values(Searching(timeline::Strategy::kOptimized), Searching(timeline::Strategy::kDepthFirst),
                                           Searching(timeline::Strategy::kHrBalancing),
                                           Searching(timeline::Strategy::kWeightedAStar),
                                           Searching(timeline::Strategy::kFeasible),
                                           Searching(timeline::Strategy::kDepthFirst, /*fixed_durations=*/true)));

// Neighbouring tasks block each other both ways, as a human reaching beside the robot's slot does.
std::vector<model::SynergyEntry> NeighbourBlocks(const model::ProcessModel& process, bool blocking) {
  std::vector<model::SynergyEntry> entries;
  for (size_t t = 0; t + 1 < process.tasks.size(); ++t) {
    entries.push_back({process.tasks[t].id, process.tasks[t + 1].id, 5.0, blocking});
    entries.push_back({process.tasks[t + 1].id, process.tasks[t].id, 5.0, blocking});
  }
  return entries;
}

// The blocking pairs a plan allocated robot / human, with the one it orders first.
struct BlockedPair {
  std::string first;
  std::string second;
  double first_expected_end_s = 0.0;
  double second_expected_start_s = 0.0;
};
std::vector<BlockedPair> PairsAsPlanned(const model::ProcessModel& process, const model::ProcessPlan& plan) {
  std::map<std::string, std::pair<std::string, const model::PlannedToken*>> placed;
  for (const auto& timeline : plan.timelines) {
    for (const auto& token : timeline.tokens) {
      if (!timeline.worker_id.empty()) placed[token.value] = {timeline.worker_id, &token};
    }
  }
  std::vector<BlockedPair> pairs;
  for (const model::SynergyEntry& entry : process.synergy) {
    const auto& [robot_worker, robot] = placed.at(entry.robot_task_id);
    const auto& [human_worker, human] = placed.at(entry.human_task_id);
    if (robot_worker != "robot" || human_worker != "human") continue;
    const bool robot_first = robot->expected_start_s <= human->expected_start_s;
    const model::PlannedToken* first = robot_first ? robot : human;
    const model::PlannedToken* second = robot_first ? human : robot;
    pairs.push_back({first->value, second->value, first->expected_end_s, second->expected_start_s});
  }
  return pairs;
}

// A blocking pair never runs at the same time, in any strategy's plan: not in its expected schedule, and
// not in any execution its network allows (the later one starts after the earlier one ends, and the
// executive waits for that end). Without the blocking flag the same pairs do overlap.
TEST_P(EveryStrategy, ABlockingPairNeverOverlaps) {
  model::ProcessModel process = MosaicModel("mosaic-9");
  ProcessPlanningOptions options = GetParam();
  options.seed = 7;
  process.synergy = NeighbourBlocks(process, /*blocking=*/false);
  auto unblocked = PlanProcess(process, options, NodeCap());
  ASSERT_TRUE(unblocked.ok()) << unblocked.status();
  int overlapping = 0;
  for (const BlockedPair& pair : PairsAsPlanned(process, unblocked->plan)) {
    overlapping += pair.second_expected_start_s < pair.first_expected_end_s - 1e-6;
  }
  EXPECT_GT(overlapping, 0) << "the case needs pairs that overlap when nothing forbids it";

  process.synergy = NeighbourBlocks(process, /*blocking=*/true);
  auto result = PlanProcess(process, options, NodeCap());
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(CheckPlan(process, result->plan, GetParam().fixed_durations).ok())
      << CheckPlan(process, result->plan, GetParam().fixed_durations);
  PlanNetworkOptions view;
  view.fixed_durations = GetParam().fixed_durations;
  const PlanNetwork network = ValueOf(BuildPlanNetwork(process, result->plan, view), "BuildPlanNetwork");
  const std::vector<BlockedPair> pairs = PairsAsPlanned(process, result->plan);
  EXPECT_FALSE(pairs.empty());
  for (const BlockedPair& pair : pairs) {
    SCOPED_TRACE(pair.first + " before " + pair.second);
    EXPECT_LE(pair.first_expected_end_s, pair.second_expected_start_s + 1e-6);
    const PlannedTask& first = network.tasks.at(pair.first);
    const PlannedTask& second = network.tasks.at(pair.second);
    EXPECT_GE(network.network.Distance(first.end, second.start).lb, -1e-6) << "an execution may overlap them";
    const auto& before = network.predecessors.at(pair.second);
    EXPECT_TRUE(std::any_of(before.begin(), before.end(), [&](const auto& p) { return p.first == pair.first; }))
        << "the executive would not wait for the earlier one's end";
  }
}

// A replan made while both tasks of a blocking pair are under way (they already overlap) still plans.
TEST(ProcessPlanner, ABlockingPairAlreadyUnderWayTogetherStillPlans) {
  model::ProcessModel process = MosaicModel("mosaic-4");
  model::Task* robot_task = nullptr;
  model::Task* human_task = nullptr;
  for (model::Task& task : process.tasks) {
    const auto may = [&](const std::string& worker) {
      return std::any_of(task.durations.begin(), task.durations.end(),
                         [&](const auto& d) { return d.worker_id == worker; });
    };
    if (!robot_task && may("robot")) {
      robot_task = &task;
    } else if (!human_task && may("human")) {
      human_task = &task;
    }
  }
  ASSERT_NE(robot_task, nullptr);
  ASSERT_NE(human_task, nullptr);
  for (auto [task, worker] : {std::pair{robot_task, "robot"}, std::pair{human_task, "human"}}) {
    std::erase_if(task->durations, [&worker = worker](const model::TaskDuration& d) { return d.worker_id != worker; });
    process.running.push_back({task->id, worker});
  }
  process.synergy = {{robot_task->id, human_task->id, 5.0, /*blocking=*/true}};
  auto result = PlanProcess(process, {}, NodeCap());
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(CheckPlan(process, result->plan).ok()) << CheckPlan(process, result->plan);
}

// A task under way cannot wait: every task it blocks, or that blocks it, comes after it, whichever order
// the search would choose otherwise (FEASIBLE's random choices take both).
TEST(ProcessPlanner, ATaskUnderWayComesBeforeEveryTaskItsBlockingPairsJoinItTo) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed)
    for (const std::string running_worker : {"robot", "human"}) {
      SCOPED_TRACE(running_worker + " seed " + std::to_string(seed));
      model::ProcessModel process = MosaicModel("mosaic-4");
      model::Task* running = nullptr;
      for (model::Task& task : process.tasks) {
        if (std::any_of(task.durations.begin(), task.durations.end(),
                        [&](const auto& d) { return d.worker_id == running_worker; })) {
          running = &task;
          break;
        }
      }
      ASSERT_NE(running, nullptr);
      std::erase_if(running->durations, [&](const model::TaskDuration& d) { return d.worker_id != running_worker; });
      process.running = {{running->id, running_worker}};
      for (const model::Task& other : process.tasks) {
        if (other.id == running->id) continue;
        if (running_worker == "robot") process.synergy.push_back({running->id, other.id, 5.0, /*blocking=*/true});
        if (running_worker == "human") process.synergy.push_back({other.id, running->id, 5.0, /*blocking=*/true});
      }
      ProcessPlanningOptions feasible;
      feasible.strategy = timeline::Strategy::kFeasible;
      feasible.seed = seed;
      auto result = PlanProcess(process, feasible, NodeCap());
      ASSERT_TRUE(result.ok()) << result.status();
      EXPECT_TRUE(CheckPlan(process, result->plan).ok()) << CheckPlan(process, result->plan);
      const model::PlannedToken* under_way = nullptr;
      std::vector<const model::PlannedToken*> others;
      for (const auto& timeline : result->plan.timelines) {
        if (timeline.worker_id.empty()) continue;
        for (const auto& token : timeline.tokens) {
          if (token.value == running->id) under_way = &token;
          if (timeline.worker_id != running_worker) others.push_back(&token);
        }
      }
      ASSERT_NE(under_way, nullptr);
      ASSERT_FALSE(others.empty());
      EXPECT_NEAR(under_way->start.lower_s, 0.0, 1e-6) << "the task under way was put off";
      EXPECT_NEAR(under_way->expected_start_s, 0.0, 1e-6);
      for (const model::PlannedToken* other : others) {
        EXPECT_GE(other->expected_start_s, under_way->expected_end_s - 1e-6) << other->value;
        EXPECT_GE(other->start.lower_s, under_way->end.lower_s - 1e-6) << other->value;
      }
    }
}

// A warm start keeps the order of the blocking pairs it planned: FEASIBLE, which stops at its first plan,
// returns the warm start itself.
TEST(ProcessPlanner, AWarmStartKeepsTheOrderOfItsBlockingPairs) {
  model::ProcessModel process = MosaicModel("mosaic-9");
  process.synergy = NeighbourBlocks(process, /*blocking=*/true);
  ProcessPlanningOptions feasible;
  feasible.strategy = timeline::Strategy::kFeasible;
  feasible.seed = 11;
  auto first = PlanProcess(process, feasible, NodeCap());
  ASSERT_TRUE(first.ok()) << first.status();
  feasible.seed = 12;
  feasible.warm_start = first->plan;
  auto again = PlanProcess(process, feasible, NodeCap());
  ASSERT_TRUE(again.ok()) << again.status();
  const std::vector<BlockedPair> before = PairsAsPlanned(process, first->plan);
  const std::vector<BlockedPair> after = PairsAsPlanned(process, again->plan);
  ASSERT_EQ(before.size(), after.size());
  ASSERT_FALSE(before.empty());
  for (size_t p = 0; p < before.size(); ++p) {
    EXPECT_EQ(before[p].first, after[p].first);
    EXPECT_EQ(before[p].second, after[p].second);
  }
  EXPECT_NEAR(again->plan.makespan_s, first->plan.makespan_s, 1e-6);
}

TEST(ProcessPlanner, OptimizedMatchesTheExhaustiveOptimumOnSmallMosaics) {
  for (const char* scene : {"mosaic-4", "mosaic-9"}) {
    SCOPED_TRACE(scene);
    const model::ProcessModel process = MosaicModel(scene);
    Termination node_cap;
    node_cap.max_iterations = 200000;
    auto result = PlanProcess(process, {}, node_cap);
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_TRUE(result->search_complete) << result->nodes_expanded << " nodes";
    EXPECT_NEAR(result->plan.makespan_s, *model::ExhaustiveMakespanOptimum(process), 1e-6);
    EXPECT_NEAR(result->lower_bound_s, result->plan.makespan_s, 1e-6);
  }
}

TEST(ProcessPlanner, PrecedencesAndHorizonAreRespected) {
  model::ProcessModel process = MosaicModel("mosaic-9");
  process.precedences = {{"DoRow_1", "DoRow_2", 1.0}, {"DoRow_2", "DoRow_3", 0.0}};
  auto result = PlanProcess(process, {}, NodeCap());
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(CheckPlan(process, result->plan).ok()) << CheckPlan(process, result->plan);

  process.max_process_time_s = result->lower_bound_s * 0.5;
  auto infeasible = PlanProcess(process, {}, NodeCap());
  EXPECT_EQ(infeasible.status().code(), absl::StatusCode::kFailedPrecondition);
}

// A released task starts no earlier than its release, whoever does it, and the plan's expected times and
// makespan count the wait.
TEST(ProcessPlanner, AReleasedTaskStartsNoEarlierThanItsRelease) {
  model::ProcessModel process = MosaicModel("mosaic-4");
  auto unreleased = PlanProcess(process, {}, NodeCap());
  ASSERT_TRUE(unreleased.ok()) << unreleased.status();
  const std::string task = process.tasks.front().id;
  process.releases = {{task, unreleased->plan.makespan_s + 10.0}};
  auto result = PlanProcess(process, {}, NodeCap());
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(CheckPlan(process, result->plan).ok()) << CheckPlan(process, result->plan);
  int found = 0;
  for (const auto& timeline : result->plan.timelines) {
    if (timeline.worker_id.empty()) continue;
    for (const auto& token : timeline.tokens) {
      if (token.value != task) continue;
      ++found;
      EXPECT_GE(token.start.lower_s, process.releases[0].earliest_start_s - 1e-6);
      EXPECT_GE(token.expected_start_s, process.releases[0].earliest_start_s - 1e-6);
    }
  }
  EXPECT_EQ(found, 1);
  EXPECT_GT(result->plan.makespan_s, process.releases[0].earliest_start_s);
  // The checker holds a plan to its model's releases.
  process.releases[0].earliest_start_s += 1000.0;
  EXPECT_FALSE(CheckPlan(process, result->plan).ok());
}

TEST(ProcessPlanner, TheCheckerCatchesABrokenPlan) {
  const model::ProcessModel process = MosaicModel("mosaic-4");
  auto result = PlanProcess(process, {}, NodeCap());
  ASSERT_TRUE(result.ok());
  model::ProcessPlan broken = result->plan;
  for (auto& timeline : broken.timelines) {
    if (timeline.worker_id == "robot" && !timeline.tokens.empty()) timeline.tokens.push_back(timeline.tokens[0]);
  }
  const absl::Status status = CheckPlan(process, broken);
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(status.message()), HasSubstr("done twice"));
}

// The paper's feasible baseline: its human share is drawn uniformly over what the allocation allows (on
// mosaic-50, the 12 white tasks and none to all 27 blue ones), not one coin flip per task (whose count
// would stay within a few tasks of the middle).
TEST(ProcessPlanner, FeasiblePlansSpreadTheirHumanShareOverTheWholeAllowedRange) {
  const model::ProcessModel process = MosaicModel("mosaic-50");
  std::set<std::string> humans;
  for (const model::Worker& worker : process.workers) {
    if (worker.kind == model::WorkerKind::kHuman) humans.insert(worker.id);
  }
  int fewest = 0, most = 0;
  for (const model::Task& task : process.tasks) {
    const auto by_human = std::count_if(task.durations.begin(), task.durations.end(),
                                        [&](const model::TaskDuration& d) { return humans.count(d.worker_id) > 0; });
    fewest += by_human == static_cast<long>(task.durations.size());
    most += by_human > 0;
  }
  ASSERT_GT(most - fewest, 20) << "mosaic-50 has fewer shared tasks than it should";
  std::vector<double> counts;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    ProcessPlanningOptions options;
    options.strategy = timeline::Strategy::kFeasible;
    options.seed = seed;
    auto result = PlanProcess(process, options, NodeCap());
    ASSERT_TRUE(result.ok()) << result.status();
    ASSERT_TRUE(CheckPlan(process, result->plan).ok()) << CheckPlan(process, result->plan);
    int human_tasks = 0;
    for (const model::PlannedTimeline& timeline : result->plan.timelines) {
      if (humans.count(timeline.worker_id)) human_tasks += static_cast<int>(timeline.tokens.size());
    }
    EXPECT_GE(human_tasks, fewest);
    EXPECT_LE(human_tasks, most);
    counts.push_back(human_tasks);
  }
  const auto [low, high] = std::minmax_element(counts.begin(), counts.end());
  EXPECT_LE(*low, fewest + 0.2 * (most - fewest)) << "no plan came near the fewest human tasks";
  EXPECT_GE(*high, most - 0.2 * (most - fewest)) << "no plan came near the most human tasks";
  const double mean = std::accumulate(counts.begin(), counts.end(), 0.0) / static_cast<double>(counts.size());
  double variance = 0.0;
  for (double c : counts) variance += (c - mean) * (c - mean) / static_cast<double>(counts.size());
  // Uniform over 28 values: sd 8.1; a coin per blue task: sd 2.6.
  EXPECT_GE(std::sqrt(variance), 6.0);
}

TEST(ProcessPlanner, APastDeadlineReturnsAtOnce) {
  const model::ProcessModel process = MosaicModel("mosaic-16");
  Termination past;
  past.deadline = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  // Unbounded otherwise, the search would run to its end and plan mosaic-16: DEADLINE_EXCEEDED shows it
  // looked at the deadline before it planned anything (no wall-clock bound needed to tell).
  auto result = PlanProcess(process, {}, past);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kDeadlineExceeded);
}

// A deadline that passes while the search expands a node leaves that node's children unmade; with nothing
// else open, the search must still tell the deadline, not that no plan exists. The deadline is made to
// pass at the k-th poll of the cancellation (which waits it out), for each of the first polls, so that one
// of them falls just before the first expansion, whatever polls come before the search.
TEST(ProcessPlanner, ADeadlinePassingDuringAnExpansionIsTheDeadlineNotInfeasibility) {
  const model::ProcessModel process = MosaicModel("mosaic-16");
  for (int k = 1; k <= 8; ++k) {
    Termination termination = Termination::After(0.05);
    int polls = 0;
    termination.cancelled = [&polls, k, deadline = termination.deadline] {
      if (++polls == k) std::this_thread::sleep_until(deadline + std::chrono::milliseconds(1));
      return false;
    };
    auto result = PlanProcess(process, {}, termination);
    if (result.ok()) continue;  // the k-th poll came after the plan was found
    EXPECT_EQ(result.status().code(), absl::StatusCode::kDeadlineExceeded)
        << "deadline at poll " << k << ": " << result.status();
  }
}

TEST(MosaicProcessModel, AFilledMosaicIsNothingToPlanAndHistoryRefinesTheEstimates) {
  model::Scene scene = ShippedScene("mosaic-4");
  MosaicModelOptions options;
  options.robot_duration = CartesianRobotDuration;
  options.human_duration = HumanReachDuration(scene.human);
  const auto estimated = MosaicProcessModel(scene, options, nullptr);
  ASSERT_TRUE(estimated.ok()) << estimated.status();
  ASSERT_EQ(estimated->tasks.size(), 4u);
  // One observation of a task the human may do: its nominal moves a quarter of the way to what was
  // observed (the estimate is worth 3 samples).
  size_t observed = estimated->tasks.size();
  for (size_t t = 0; t < estimated->tasks.size() && observed == estimated->tasks.size(); ++t) {
    for (const model::TaskDuration& duration : estimated->tasks[t].durations) {
      if (duration.worker_id == "human") observed = t;
    }
  }
  ASSERT_LT(observed, estimated->tasks.size());
  DurationHistory history;
  history[{"human", estimated->tasks[observed].id}] = {42.0};
  const auto learned = MosaicProcessModel(scene, options, &history);
  ASSERT_TRUE(learned.ok()) << learned.status();
  int checked = 0;
  for (size_t d = 0; d < learned->tasks[observed].durations.size(); ++d) {
    const model::TaskDuration& duration = learned->tasks[observed].durations[d];
    if (duration.worker_id != "human") continue;
    EXPECT_DOUBLE_EQ(duration.nominal_s, (3.0 * estimated->tasks[observed].durations[d].nominal_s + 42.0) / 4.0);
    ++checked;
  }
  EXPECT_EQ(checked, 1);
  for (model::Slot& slot : scene.slots) slot.filled_by = "some-cube";
  const auto filled = MosaicProcessModel(scene, options, nullptr);
  EXPECT_EQ(filled.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(filled.status().message()), HasSubstr("every slot of the stored mosaic (4) is filled"));
}

TEST(ProcessPlanner, AllocationFollowsTheColours) {
  const model::ProcessModel process = MosaicModel("mosaic-16");
  auto result = PlanProcess(process, {}, NodeCap());
  ASSERT_TRUE(result.ok());
  for (const auto& timeline : result->plan.timelines) {
    if (timeline.worker_id.empty()) continue;
    for (const auto& token : timeline.tokens) {
      const auto task = std::find_if(process.tasks.begin(), process.tasks.end(), [&](const auto& t) { return t.id == token.value; });
      ASSERT_NE(task, process.tasks.end());
      const bool allowed = std::any_of(task->durations.begin(), task->durations.end(),
                                       [&](const auto& d) { return d.worker_id == timeline.worker_id; });
      EXPECT_TRUE(allowed) << token.value << " on " << timeline.worker_id;
    }
  }
}

TEST(MovementLevel, EveryCubeServesOneSlotOfItsColourAndThePlanChecks) {
  for (const char* name : {"mosaic-9", "mosaic-9-all-cubes"}) {
    SCOPED_TRACE(name);
    const model::Scene scene = ShippedScene(name);
    MosaicModelOptions options;
    options.robot_duration = CartesianRobotDuration;
    options.human_duration = HumanReachDuration(scene.human);
    // Its search over the cubes of each slot does not end: capped where it already holds a plan.
    auto result = PlanMovementLevel(scene, options, {}, NodeCap(2000));
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_TRUE(CheckPlan(result->realized_model, result->planning.plan).ok())
        << CheckPlan(result->realized_model, result->planning.plan);
    ASSERT_EQ(result->cube_of_task.size(), 9u);
    std::set<std::string> cubes;
    for (const auto& [task, cube] : result->cube_of_task) {
      EXPECT_TRUE(cubes.insert(cube).second) << cube << " used twice";
      const auto object = std::find_if(scene.objects.begin(), scene.objects.end(),
                                       [&cube = cube](const auto& o) { return o.id == cube; });
      const auto slot = std::find_if(scene.slots.begin(), scene.slots.end(),
                                     [&task = task](const auto& s) { return "PickPlace_" + s.label == task; });
      ASSERT_NE(object, scene.objects.end());
      ASSERT_NE(slot, scene.slots.end());
      EXPECT_TRUE(model::HasAllTags(object->tags, slot->required_tags)) << cube << " into " << task;
    }
    // The all-cubes variant offers 50 cubes: many more alternatives than the 9-cube supply.
    EXPECT_GE(result->alternatives, 9);
  }
}

}  // namespace
}  // namespace tandem::process
