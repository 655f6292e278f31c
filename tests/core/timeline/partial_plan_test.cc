// PartialPlan's incremental state: a checkpoint and rollback restore a plan exactly, a refused refinement
// included, and the expected times it keeps up to date equal a longest-path computation from scratch.

#include "core/timeline/partial_plan.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace tandem::timeline {
namespace {

// A goal that requires `tasks` tasks (each during it), every task done on worker A or worker B (two
// exclusive timelines) with its own durations; `horizon` bounds every token.
Domain TwoWorkerDomain(int tasks, double horizon) {
  Domain d;
  d.horizon = horizon;
  d.state_variables.push_back({"production", {{"goal", {0.0, temporal::kInfinity}, 0.0}}, false});
  StateVariable group{"tasks", {}, false};
  StateVariable a{"A", {}, true};
  StateVariable b{"B", {}, true};
  SynchronizationRule goal{{0, 0}, {{}}};
  for (int t = 0; t < tasks; ++t) {
    const std::string name = "task" + std::to_string(t);
    group.values.push_back({name, {0.0, temporal::kInfinity}, 0.0});
    goal.alternatives[0].requirements.push_back({{1, t}, Relation::kDuring});
    const double on_a = 2.0 + t % 3;
    const double on_b = 3.0 + t % 2;
    a.values.push_back({name, {on_a - 0.5, on_a + 0.5}, on_a, Controllability::kPartiallyControllable});
    b.values.push_back({name, {on_b - 1.0, on_b + 1.0}, on_b, Controllability::kUncontrollable});
    d.rules.push_back({{1, t}, {{{{{2, t}, Relation::kEquals}}}, {{{{3, t}, Relation::kEquals}}}}});
  }
  d.state_variables.push_back(std::move(group));
  d.state_variables.push_back(std::move(a));
  d.state_variables.push_back(std::move(b));
  d.rules.push_back(std::move(goal));
  d.goals = {{0, 0}};
  if (tasks >= 2) d.orderings.push_back({{1, 0}, {1, 1}, 1.5});  // task1 starts 1.5 s after task0 ends
  return d;
}

// Everything a rollback must restore, read through the public interface.
struct Snapshot {
  std::vector<std::pair<int, int>> tokens;  // (state variable, value) of each
  std::vector<std::pair<bool, bool>> flags; // (expanded, sequenced)
  std::vector<std::vector<int>> sequences;
  std::vector<double> distances;  // the network's whole matrix
  std::vector<double> expected;
  size_t constraints = 0;

  static Snapshot Of(const PartialPlan& plan) {
    Snapshot s;
    for (const Token& token : plan.tokens()) {
      s.tokens.emplace_back(token.value.state_variable, token.value.value);
      s.flags.emplace_back(token.expanded, token.sequenced);
    }
    for (size_t sv = 0; sv < plan.index().domain.state_variables.size(); ++sv) {
      s.sequences.push_back(plan.sequence(static_cast<int>(sv)));
    }
    const auto& network = plan.network();
    for (int i = 0; i < network.num_points(); ++i) {
      for (int j = 0; j < network.num_points(); ++j) s.distances.push_back(network.UpperBound(i, j));
    }
    s.expected = plan.ExpectedTimes();
    s.constraints = network.constraints().size();
    return s;
  }
  bool operator==(const Snapshot&) const = default;
};

// The expected times from scratch: Bellman-Ford over the lower bounds and the tokens' expected durations.
std::vector<double> LongestPaths(const PartialPlan& plan) {
  const auto& network = plan.network();
  std::vector<double> time(static_cast<size_t>(network.num_points()), 0.0);
  for (int pass = 0; pass < network.num_points(); ++pass) {
    auto relax = [&](int from, int to, double w) {
      if (time[from] + w > time[to] + 1e-12) time[to] = time[from] + w;
    };
    for (const auto& c : network.constraints()) {
      if (std::isfinite(c.bounds.lb)) relax(c.from, c.to, c.bounds.lb);
    }
    for (const Token& token : plan.tokens()) {
      relax(token.start, token.end, plan.index().domain.value(token.value).expected_duration);
    }
  }
  return time;
}

// A random refinement of an open flaw: a rule's alternative or a place in a sequence.
absl::Status RandomRefinement(PartialPlan& plan, std::mt19937& random, bool& none_left) {
  const auto& tokens = plan.tokens();
  std::vector<int> open;
  for (int t = 0; t < static_cast<int>(tokens.size()); ++t) {
    if (!tokens[t].expanded || !tokens[t].sequenced) open.push_back(t);
  }
  none_left = open.empty();
  if (none_left) return absl::OkStatus();
  const int t = open[std::uniform_int_distribution<size_t>(0, open.size() - 1)(random)];
  if (!tokens[t].expanded) {
    const auto& index = plan.index();
    const int rule = index.rule_of[tokens[t].value.state_variable][tokens[t].value.value];
    const int alternatives = static_cast<int>(index.domain.rules[rule].alternatives.size());
    return plan.Expand(t, std::uniform_int_distribution<int>(0, alternatives - 1)(random));
  }
  const int length = static_cast<int>(plan.sequence(tokens[t].value.state_variable).size());
  return plan.Sequence(t, std::uniform_int_distribution<int>(0, length)(random));
}

TEST(PartialPlan, RollbackRestoresThePlanExactlyAndExpectedTimesStayLongestPaths) {
  const Domain domain = TwoWorkerDomain(6, 40.0);  // the index refers to it
  auto index = std::make_shared<const DomainIndex>(domain);
  for (unsigned seed = 1; seed <= 40; ++seed) {
    SCOPED_TRACE(seed);
    std::mt19937 random(seed);
    auto root = PartialPlan::Initial(index);
    ASSERT_TRUE(root.ok()) << root.status();
    PartialPlan plan = *root;
    plan.set_explains_conflicts(false);
    const Snapshot initial = Snapshot::Of(plan);
    const PlanCheckpoint outermost = plan.Checkpoint();
    for (int step = 0; step < 40; ++step) {
      const Snapshot before = Snapshot::Of(plan);
      const PlanCheckpoint checkpoint = plan.Checkpoint();
      bool none_left = false;
      const absl::Status refined = RandomRefinement(plan, random, none_left);
      if (none_left) {
        plan.Rollback(checkpoint);
        break;
      }
      // A refused refinement, or every third one, is undone; the rest stay under the open checkpoint.
      if (!refined.ok() || step % 3 == 0) {
        plan.Rollback(checkpoint);
        EXPECT_EQ(Snapshot::Of(plan), before) << "step " << step << ": " << refined;
      } else {
        EXPECT_EQ(plan.ExpectedTimes(), LongestPaths(plan)) << "step " << step;
      }
    }
    plan.Rollback(outermost);
    EXPECT_EQ(Snapshot::Of(plan), initial);
    // The restored plan refines exactly as a fresh one does.
    PartialPlan fresh = *root;
    ASSERT_TRUE(fresh.Expand(0, 0).ok());
    ASSERT_TRUE(plan.Expand(0, 0).ok());
    EXPECT_EQ(Snapshot::Of(plan), Snapshot::Of(fresh));
  }
}

TEST(PartialPlan, ARefusedRefinementIsUndoneByRollbackAndExplainedOnlyWhenAsked) {
  // A horizon of 1 s: task0 takes at least 1.5 s on A, so putting it there is refused.
  const Domain domain = TwoWorkerDomain(1, 1.0);
  auto index = std::make_shared<const DomainIndex>(domain);
  for (const bool explains : {true, false}) {
    SCOPED_TRACE(explains);
    auto plan = PartialPlan::Initial(index);
    ASSERT_TRUE(plan.ok()) << plan.status();
    plan->set_explains_conflicts(explains);
    ASSERT_TRUE(plan->Expand(0, 0).ok());  // the goal requires task0
    const Snapshot before = Snapshot::Of(*plan);
    const PlanCheckpoint checkpoint = plan->Checkpoint();
    const absl::Status refused = plan->Expand(1, 0);
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.code(), absl::StatusCode::kFailedPrecondition);
    EXPECT_EQ(refused.message().find("negative cycle") != std::string_view::npos, explains) << refused;
    plan->Rollback(checkpoint);
    EXPECT_EQ(Snapshot::Of(*plan), before);
  }
}

// TwoWorkerDomain with task0 on A excluded from every other task on B (as a robot's place that the
// person's reach blocks).
Domain ExcludingDomain(int tasks) {
  Domain d = TwoWorkerDomain(tasks, 200.0);
  for (int t = 1; t < tasks; ++t) d.exclusions.push_back({{2, 0}, {3, t}});
  return d;
}

// Refines `plan` at random, separating excluded pairs too, until nothing is open; each Evaluate() along
// the way goes to `bounds`. False when a refinement was refused (the plan is then dropped).
bool CompleteAtRandom(PartialPlan& plan, std::mt19937& random, std::vector<double>& bounds) {
  for (int step = 0; step < 200; ++step) {
    bounds.push_back(plan.Evaluate().makespan);
    if (const auto pair = plan.UnseparatedPair()) {
      const bool flip = std::uniform_int_distribution<int>(0, 1)(random) == 1;
      if (!(flip ? plan.Separate(pair->second, pair->first) : plan.Separate(pair->first, pair->second)).ok())
        return false;
      continue;
    }
    bool none_left = false;
    if (!RandomRefinement(plan, random, none_left).ok()) return false;
    if (none_left) return true;
  }
  return false;
}

TEST(PartialPlan, TheMakespanBoundWithExclusionsNeverPassesAnyCompletion) {
  const Domain domain = ExcludingDomain(5);
  auto index = std::make_shared<const DomainIndex>(domain);
  int completed = 0;
  for (unsigned seed = 1; seed <= 200; ++seed) {
    SCOPED_TRACE(seed);
    std::mt19937 random(seed);
    auto root = PartialPlan::Initial(index);
    ASSERT_TRUE(root.ok()) << root.status();
    PartialPlan plan = *root;
    plan.set_explains_conflicts(false);
    std::vector<double> bounds;
    if (!CompleteAtRandom(plan, random, bounds)) continue;
    ++completed;
    double makespan = 0.0;
    for (const Token& token : plan.tokens()) makespan = std::max(makespan, plan.ExpectedTimes()[token.end]);
    // 1e-6: the two-timeline bound's bisection stops within 1e-7 above its value.
    for (size_t step = 0; step < bounds.size(); ++step) {
      EXPECT_LE(bounds[step], makespan + 1e-6) << "step " << step << " bounds the completion's makespan from above";
    }
  }
  EXPECT_GT(completed, 100);
}

TEST(PartialPlan, AnExcludedTaskCountsAsIdleTimeOnTheOtherTimeline) {
  // task0 on A (2 s); tasks 1 and 2 on B (4 + 3 s). task0 may run beside neither, so B stands idle for
  // it: no completion ends before 2 + 7 = 9 s. Without the exclusion the bound is the expected path,
  // task0, TwoWorkerDomain's 1.5-s gap, then task1: 2 + 1.5 + 4 = 7.5 s.
  // A model that repeats an exclusion means it once.
  Domain repeated = ExcludingDomain(3);
  repeated.exclusions.push_back(repeated.exclusions.front());
  for (const bool excluded : {false, true}) {
    SCOPED_TRACE(excluded);
    const Domain domain = excluded ? repeated : TwoWorkerDomain(3, 200.0);
    auto index = std::make_shared<const DomainIndex>(domain);
    auto plan = PartialPlan::Initial(index);
    ASSERT_TRUE(plan.ok()) << plan.status();
    ASSERT_TRUE(plan->Expand(0, 0).ok());  // the goal: tokens 1..3, the tasks
    ASSERT_TRUE(plan->Expand(1, 0).ok());  // task0 on A
    ASSERT_TRUE(plan->Expand(2, 1).ok());  // task1 on B
    ASSERT_TRUE(plan->Expand(3, 1).ok());  // task2 on B
    EXPECT_NEAR(plan->Evaluate().makespan, excluded ? 9.0 : 7.5, 1e-9);
  }
}

}  // namespace
}  // namespace tandem::timeline
