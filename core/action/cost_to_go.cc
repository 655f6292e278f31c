#include "core/action/cost_to_go.h"

#include <limits>
#include <map>
#include <string>
#include <utility>

namespace tandem::action {
namespace {

using Group = std::pair<std::string, int>;  // (object_id, grasp_index)

// The [begin, end) range of each group's goals in a movement's sorted goal list.
std::map<Group, std::pair<size_t, size_t>> GroupRanges(const std::vector<Goal>& goals) {
  std::map<Group, std::pair<size_t, size_t>> ranges;
  for (size_t i = 0; i < goals.size(); ++i) {
    const Group group{goals[i].object_id, goals[i].grasp_index};
    auto [it, inserted] = ranges.try_emplace(group, i, i + 1);
    if (!inserted) it->second.second = i + 1;
  }
  return ranges;
}

}  // namespace

CostToGo ComputeCostToGo(const ActionGoals& goals, const motion::JointMetric& metric) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  const size_t movements = goals.movements.size();
  CostToGo result;
  result.cost.resize(movements);
  if (movements == 0) return result;
  result.cost[movements - 1].assign(goals.movements[movements - 1].goals.size(), 0.0);
  for (size_t m = movements - 1; m-- > 0;) {
    const std::vector<Goal>& here = goals.movements[m].goals;
    const std::vector<Goal>& next = goals.movements[m + 1].goals;
    const std::vector<double>& next_cost = result.cost[m + 1];
    const auto next_ranges = GroupRanges(next);
    std::vector<double>& cost = result.cost[m];
    cost.assign(here.size(), kInfinity);
    for (size_t i = 0; i < here.size(); ++i) {
      const auto range = next_ranges.find({here[i].object_id, here[i].grasp_index});
      if (range == next_ranges.end()) continue;
      for (size_t j = range->second.first; j < range->second.second; ++j) {
        if (next_cost[j] == kInfinity) continue;
        cost[i] = std::min(cost[i], metric.Distance(here[i].q, next[j].q) + next_cost[j]);
      }
    }
  }
  return result;
}

}  // namespace tandem::action
