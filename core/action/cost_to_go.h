#pragma once
// Lower bounds of the cost still ahead of an action from each of its goals, for the look-ahead strategy:
// the cheapest chain of straight joint-space segments from a goal of movement m through one goal of each
// later movement, every goal of the chain keeping the object and grasp of the first (choosing a goal fixes
// them). No collision-free path between two configurations is shorter than the straight segment, so each
// bound is admissible; in this cell most approach and retreat segments are free, so it is often exact.
//
// Dynamic programming backwards over the movements, within each (object, grasp) group: the goals of a
// movement are sorted by group (goal_generation), so a group is one contiguous range per movement and the
// cost is sum over movements of (group size)^2 distance evaluations.

#include <vector>

#include "core/action/goal_generation.h"
#include "core/motion/joint_metric.h"

namespace tandem::action {

// cost[m][i]: the bound from goals.movements[m].goals[i] to the end of the action; 0 for the last movement,
// infinity where no chain of the same object and grasp reaches the end.
struct CostToGo {
  std::vector<std::vector<double>> cost;
};

CostToGo ComputeCostToGo(const ActionGoals& goals, const motion::JointMetric& metric);

}  // namespace tandem::action
