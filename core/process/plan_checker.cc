#include "core/process/plan_checker.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/common/quote.h"
#include "core/common/str_cat.h"
#include "core/temporal/controllability.h"
#include "core/process/plan_network.h"
#include "core/temporal/temporal_network.h"

namespace tandem::process {
namespace {

// Windows and times are compared with this slack (s).
constexpr double kTolerance = 1e-6;

absl::Status Violation(const std::string& what) { return absl::FailedPreconditionError(StrCat("plan check: ", what)); }

}  // namespace

absl::Status CheckPlan(const model::ProcessModel& model, const model::ProcessPlan& plan, bool fixed_durations) {
  PlanNetworkOptions options;
  options.fixed_durations = fixed_durations;
  options.plan_windows = true;
  options.tolerance = kTolerance;
  absl::StatusOr<PlanNetwork> built = BuildPlanNetwork(model, plan, options);
  if (!built.ok()) return Violation(std::string(built.status().message()));
  const temporal::TemporalNetwork& network = built->network;
  const std::map<std::string, PlannedTask>& placed = built->tasks;
  for (const model::RunningTask& running : model.running) {
    const std::vector<std::string>& sequence = built->sequences[running.worker_id];
    if (sequence.empty() || sequence.front() != running.task_id) {
      return Violation(StrCat("running task ", Quoted(running.task_id), " is not the first of ", Quoted(running.worker_id)));
    }
  }
  if (auto s = temporal::CheckPseudoControllability(network); !s.ok()) return Violation(std::string(s.message()));
  if (auto s = temporal::CheckDynamicControllability(network); !s.ok()) return Violation(std::string(s.message()));

  // The expected schedule: as early as possible, nominal durations, in timeline order and precedences.
  std::map<std::string, double> expected_end;
  double makespan = 0.0;
  for (int pass = 0; pass <= static_cast<int>(placed.size()); ++pass) {
    bool changed = false;
    for (const auto& timeline : plan.timelines) {
      if (timeline.worker_id.empty()) continue;
      double ready = 0.0;
      for (const auto& token : timeline.tokens) {
        double start = std::max(ready, network.Earliest(placed.at(token.value).start));
        if (auto predecessors = built->predecessors.find(token.value); predecessors != built->predecessors.end()) {
          for (const auto& [before, gap] : predecessors->second) {
            if (expected_end.count(before)) start = std::max(start, expected_end[before] + gap);
          }
        }
        const double end = start + placed.at(token.value).duration.nominal_s;
        if (!expected_end.count(token.value) || std::abs(expected_end[token.value] - end) > kTolerance) changed = true;
        expected_end[token.value] = end;
        ready = end;
        makespan = std::max(makespan, end);
      }
    }
    if (!changed) break;
  }
  if (std::abs(makespan - plan.makespan_s) > 1e-3 * std::max(1.0, makespan)) {
    return Violation(StrCat("reported makespan ", plan.makespan_s, " s but the timelines give ", makespan, " s"));
  }
  return absl::OkStatus();
}

}  // namespace tandem::process
