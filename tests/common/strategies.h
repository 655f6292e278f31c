#pragma once
// A process strategy as the API names it, for tests parametrized over all of them: a search
// (timeline::Strategy), or the fixed-duration baseline (a depth-first first plan on nominal durations).

#include "core/process/process_planner.h"

namespace tandem::testing {

inline process::ProcessPlanningOptions Searching(timeline::Strategy strategy, bool fixed_durations = false) {
  process::ProcessPlanningOptions options;
  options.strategy = strategy;
  options.fixed_durations = fixed_durations;
  return options;
}

}  // namespace tandem::testing
