#include "core/model/process_bounds.h"

#include "core/common/str_cat.h"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <string>
#include <vector>

namespace tandem::model {
namespace {

constexpr size_t kMaxExhaustiveTasks = 12;
constexpr std::int64_t kMaxExhaustiveNodes = 50'000'000;

// Each task's duration per worker index (infinity where the worker may not do it): the nominal one, or
// with `upper` the longest one the plan must allow for (the worker chooses it unless it is controllable).
std::vector<std::vector<double>> DurationTable(const ProcessModel& model, bool upper = false) {
  std::map<std::string, size_t> worker_index;
  for (size_t w = 0; w < model.workers.size(); ++w) worker_index[model.workers[w].id] = w;
  auto duration_of = [&](const TaskDuration& duration) {
    if (!upper) return duration.nominal_s;
    const Worker& worker = model.workers[worker_index.at(duration.worker_id)];
    return EffectiveControllability(worker) == Controllability::kControllable ? duration.min_s() : duration.max_s();
  };
  std::vector<std::vector<double>> table(model.tasks.size(),
                                         std::vector<double>(model.workers.size(), std::numeric_limits<double>::infinity()));
  for (size_t t = 0; t < model.tasks.size(); ++t) {
    for (const auto& duration : model.tasks[t].durations) {
      table[t][worker_index.at(duration.worker_id)] = duration_of(duration);
    }
  }
  return table;
}

// Two workers: the fractional allocation that minimizes the larger load. Tasks sorted by how much cheaper
// they are for worker 0 relative to worker 1 go to worker 0 first; for a candidate C the greedy fill is
// feasible iff worker 1's remainder fits in C, and feasibility is monotone in C, so bisection finds the
// optimum of the linear relaxation.
double TwoWorkerLoadBound(const std::vector<std::vector<double>>& table) {
  double fixed[2] = {0.0, 0.0};
  std::vector<std::pair<double, double>> shared;  // (d0, d1) of tasks either worker may do
  for (const auto& row : table) {
    const bool can0 = std::isfinite(row[0]);
    const bool can1 = std::isfinite(row[1]);
    if (can0 && can1) {
      shared.emplace_back(row[0], row[1]);
    } else if (can0) {
      fixed[0] += row[0];
    } else if (can1) {
      fixed[1] += row[1];
    }
  }
  std::sort(shared.begin(), shared.end(),
            [](const auto& a, const auto& b) { return a.first * b.second < b.first * a.second; });
  auto feasible = [&](double c) {
    double load0 = fixed[0];
    double load1 = fixed[1];
    if (load0 > c || load1 > c) return false;
    for (const auto& [d0, d1] : shared) {
      const double share0 = std::clamp((c - load0) / d0, 0.0, 1.0);
      load0 += share0 * d0;
      load1 += (1.0 - share0) * d1;
    }
    return load1 <= c;
  };
  double low = std::max(fixed[0], fixed[1]);
  double high = low;
  for (const auto& [d0, d1] : shared) high += std::min(d0, d1);
  for (int iteration = 0; iteration < 100 && high - low > 1e-9 * std::max(1.0, high); ++iteration) {
    const double middle = 0.5 * (low + high);
    (feasible(middle) ? high : low) = middle;
  }
  return high;
}

double LoadBound(const std::vector<std::vector<double>>& table, size_t workers) {
  if (workers == 2) return TwoWorkerLoadBound(table);
  double total = 0.0;
  for (const auto& row : table) total += *std::min_element(row.begin(), row.end());
  return workers == 0 ? 0.0 : total / static_cast<double>(workers);
}

// The longest chain of precedences with each task at its least duration in `table`, and its last task.
ChainBound CriticalPath(const ProcessModel& model, const std::vector<std::vector<double>>& table) {
  // Each task and each target is a node; a target spans its tasks (starts with the first, ends with the last).
  std::map<std::string, double> fastest;
  for (size_t t = 0; t < model.tasks.size(); ++t) {
    fastest[model.tasks[t].id] = *std::min_element(table[t].begin(), table[t].end());
  }
  std::map<std::string, std::vector<std::string>> members;
  for (const auto& target : model.targets) members[target.id] = target.task_ids;
  std::map<std::string, std::vector<const Precedence*>> incoming;
  for (const auto& precedence : model.precedences) incoming[precedence.after].push_back(&precedence);

  // Earliest finish of a node with its precedences; a target's tasks inherit the target's predecessors.
  std::map<std::string, double> memo_finish;
  std::function<double(const std::string&)> earliest_start;
  std::function<double(const std::string&)> earliest_finish = [&](const std::string& id) -> double {
    if (auto it = memo_finish.find(id); it != memo_finish.end()) return it->second;
    double finish = 0.0;
    if (auto target = members.find(id); target != members.end()) {
      for (const auto& task : target->second) finish = std::max(finish, earliest_finish(task));
    } else {
      finish = earliest_start(id) + fastest[id];
    }
    return memo_finish[id] = finish;
  };
  std::map<std::string, std::string> target_of;
  for (const auto& target : model.targets) {
    for (const auto& task : target.task_ids) target_of[task] = target.id;
  }
  earliest_start = [&](const std::string& id) -> double {
    double start = 0.0;
    auto add = [&](const std::string& node) {
      for (const Precedence* precedence : incoming[node]) {
        start = std::max(start, earliest_finish(precedence->before) + precedence->min_gap_s);
      }
    };
    add(id);
    if (auto target = target_of.find(id); target != target_of.end()) add(target->second);
    return start;
  };
  ChainBound longest;
  for (const auto& task : model.tasks) {
    if (const double finish = earliest_finish(task.id); finish > longest.finish_s) longest = {finish, task.id};
  }
  return longest;
}

// Every schedule a plan can have, by branch and bound: tasks are appended one at a time to a worker's
// sequence, each starting as early as its worker and its predecessors allow (as the plan's expected
// schedule does), in increasing (start, task index) order so that each set of worker sequences is met
// once. The expected makespan is minimized over the schedules whose worst case (every duration the
// workers choose at its upper bound) ends within the horizon: those whose durations can be guaranteed.
class ExhaustiveSchedules {
 public:
  ExhaustiveSchedules(const ProcessModel& model, bool fixed_durations)
      : nominal_(DurationTable(model)),
        worst_(fixed_durations ? nominal_ : DurationTable(model, /*upper=*/true)),
        horizon_(model.max_process_time_s > 0.0 ? model.max_process_time_s : std::numeric_limits<double>::infinity()),
        predecessors_(model.tasks.size()),
        end_(model.tasks.size(), 0.0),
        worst_end_(model.tasks.size(), 0.0),
        placed_(model.tasks.size(), false),
        worker_end_(model.workers.size(), 0.0),
        worker_worst_end_(model.workers.size(), 0.0),
        worker_last_task_(model.workers.size(), -1),
        orders_matter_(!model.precedences.empty()) {
    std::map<std::string, size_t> task_index;
    for (size_t t = 0; t < model.tasks.size(); ++t) task_index[model.tasks[t].id] = t;
    for (const Precedence& precedence : TaskPrecedences(model)) {
      predecessors_[task_index.at(precedence.after)].push_back({task_index.at(precedence.before), precedence.min_gap_s});
    }
  }

  // False when the enumeration was cut off at kMaxExhaustiveNodes.
  bool Run() {
    Place(0, -std::numeric_limits<double>::infinity(), 0, 0.0);
    return nodes_ <= kMaxExhaustiveNodes;
  }
  // The least expected makespan, or infinity if no schedule can be guaranteed within the horizon.
  double best() const { return best_; }

 private:
  struct Predecessor {
    size_t task;
    double gap_s;
  };

  void Place(size_t placed, double last_start, size_t last_task, double makespan) {
    if (++nodes_ > kMaxExhaustiveNodes) return;
    if (placed == placed_.size()) {
      best_ = std::min(best_, makespan);
      return;
    }
    for (size_t t = 0; t < placed_.size(); ++t) {
      if (placed_[t]) continue;
      double ready = 0.0;
      double worst_ready = 0.0;
      bool predecessors_placed = true;
      for (const Predecessor& p : predecessors_[t]) {
        predecessors_placed = predecessors_placed && placed_[p.task];
        ready = std::max(ready, end_[p.task] + p.gap_s);
        worst_ready = std::max(worst_ready, worst_end_[p.task] + p.gap_s);
      }
      if (!predecessors_placed) continue;
      for (size_t w = 0; w < worker_end_.size(); ++w) {
        if (!std::isfinite(nominal_[t][w])) continue;
        const double start = std::max(ready, worker_end_[w]);
        if (start < last_start || (start == last_start && t < last_task)) continue;
        if (!orders_matter_ && static_cast<int>(t) < worker_last_task_[w]) continue;
        const double end = start + nominal_[t][w];
        const double worst_end = std::max(worst_ready, worker_worst_end_[w]) + worst_[t][w];
        if (worst_end > horizon_ + 1e-9 || std::max(makespan, end) >= best_) continue;
        const double saved_end = worker_end_[w];
        const double saved_worst_end = worker_worst_end_[w];
        const int saved_last_task = worker_last_task_[w];
        worker_last_task_[w] = static_cast<int>(t);
        placed_[t] = true;
        end_[t] = end;
        worst_end_[t] = worst_end;
        worker_end_[w] = end;
        worker_worst_end_[w] = worst_end;
        Place(placed + 1, start, t, std::max(makespan, end));
        worker_end_[w] = saved_end;
        worker_worst_end_[w] = saved_worst_end;
        worker_last_task_[w] = saved_last_task;
        placed_[t] = false;
      }
    }
  }

  const std::vector<std::vector<double>> nominal_;
  const std::vector<std::vector<double>> worst_;
  const double horizon_;
  std::vector<std::vector<Predecessor>> predecessors_;
  std::vector<double> end_;
  std::vector<double> worst_end_;
  std::vector<bool> placed_;
  std::vector<double> worker_end_;
  std::vector<double> worker_worst_end_;
  std::vector<int> worker_last_task_;
  // Without precedences a worker's tasks run back to back in any order: one order per allocation is enough.
  const bool orders_matter_;
  double best_ = std::numeric_limits<double>::infinity();
  std::int64_t nodes_ = 0;
};

}  // namespace

MakespanLowerBound ComputeMakespanLowerBound(const ProcessModel& model) {
  const auto table = DurationTable(model);
  return {CriticalPath(model, table).finish_s, LoadBound(table, model.workers.size())};
}

ChainBound ComputeGuaranteedCriticalPath(const ProcessModel& model) {
  return CriticalPath(model, DurationTable(model, /*upper=*/true));
}

absl::StatusOr<double> ExhaustiveMakespanOptimum(const ProcessModel& model, bool fixed_durations) {
  const size_t tasks = model.tasks.size();
  if (tasks > kMaxExhaustiveTasks) {
    return absl::InvalidArgumentError(StrCat("exhaustive optimum: ", tasks, " tasks, at most ", kMaxExhaustiveTasks));
  }
  ExhaustiveSchedules search(model, fixed_durations);
  if (!search.Run()) {
    return absl::InvalidArgumentError(
        StrCat("exhaustive optimum: more than ", kMaxExhaustiveNodes, " schedules to enumerate"));
  }
  if (!std::isfinite(search.best())) {
    return absl::FailedPreconditionError("exhaustive optimum: no plan keeps every duration within max_process_time_s");
  }
  return search.best();
}

}  // namespace tandem::model
