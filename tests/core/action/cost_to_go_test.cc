#include "core/action/cost_to_go.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "tests/core/collision/test_cell.h"

namespace tandem::action {
namespace {

const motion::JointMetric& Metric() {
  static const motion::JointMetric metric(collision::testing::Robot().joints(), 1.0);
  return metric;
}

Goal At(const std::string& object, int grasp, std::vector<double> q) { return {object, grasp, std::move(q)}; }

std::vector<double> Q(double track, double pan) { return {track, pan, 0, 0, 0, 0, 0}; }

TEST(CostToGoTest, ChainsTheNearestGoalsOfTheSameObjectAndGrasp) {
  ActionGoals goals;
  goals.movements.resize(3);
  goals.movements[0].goals = {At("a", 0, Q(0, 0)), At("b", 0, Q(0.5, 0))};
  // Object a: two ways on, one near (0.1) and one far (1.0); b continues only in grasp 1, which b's first
  // goal does not have.
  goals.movements[1].goals = {At("a", 0, Q(0, 0.1)), At("a", 0, Q(0, 1.0)), At("b", 1, Q(0.5, 0))};
  goals.movements[2].goals = {At("a", 0, Q(0, 1.0)), At("b", 1, Q(0.5, 0))};
  const CostToGo ctg = ComputeCostToGo(goals, Metric());
  ASSERT_EQ(ctg.cost.size(), 3u);
  EXPECT_EQ(ctg.cost[2], std::vector<double>({0.0, 0.0}));
  // Through (0, 0.1): 0.1 + 0.9 = 1.0; through (0, 1.0): 1.0 + 0 = 1.0.
  EXPECT_NEAR(ctg.cost[1][0], 0.9, 1e-12);
  EXPECT_NEAR(ctg.cost[1][1], 0.0, 1e-12);
  EXPECT_NEAR(ctg.cost[0][0], 1.0, 1e-12);
  EXPECT_EQ(ctg.cost[0][1], std::numeric_limits<double>::infinity());
}

TEST(CostToGoTest, MatchesBruteForceOnRandomGoalSets) {
  std::mt19937 random(3);
  std::uniform_real_distribution<double> position(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    ActionGoals goals;
    goals.movements.resize(4);
    for (auto& movement : goals.movements) {
      for (const char* object : {"a", "b"}) {
        for (int grasp = 0; grasp < 2; ++grasp) {
          const int count = 1 + static_cast<int>(random() % 3);
          for (int k = 0; k < count; ++k) movement.goals.push_back(At(object, grasp, Q(position(random), position(random))));
        }
      }
    }
    const CostToGo ctg = ComputeCostToGo(goals, Metric());
    // Brute force over every chain from each goal of movement 0.
    for (size_t i = 0; i < goals.movements[0].goals.size(); ++i) {
      const Goal& g0 = goals.movements[0].goals[i];
      double best = std::numeric_limits<double>::infinity();
      for (const Goal& g1 : goals.movements[1].goals) {
        for (const Goal& g2 : goals.movements[2].goals) {
          for (const Goal& g3 : goals.movements[3].goals) {
            const auto same = [&](const Goal& g) { return g.object_id == g0.object_id && g.grasp_index == g0.grasp_index; };
            if (!same(g1) || !same(g2) || !same(g3)) continue;
            best = std::min(best, Metric().Distance(g0.q, g1.q) + Metric().Distance(g1.q, g2.q) + Metric().Distance(g2.q, g3.q));
          }
        }
      }
      EXPECT_NEAR(ctg.cost[0][i], best, 1e-9);
    }
  }
}

}  // namespace
}  // namespace tandem::action
