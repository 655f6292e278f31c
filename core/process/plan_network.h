#pragma once
// The temporal network of a process plan, rebuilt from the plan's worker timelines and the model alone:
// each worker's tokens in timeline order, every task's duration from the model (a contingent link unless
// its worker is controllable), the precedences between tasks (a target's precedence holds for each of its
// tasks), each blocking pair of the synergy ordered (the task already running first, else the one whose
// start's lower bound is earlier, then the one expected earlier), and the horizon. The plan checker judges a plan on
// it; the executive dispatches on it.

#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/process_model.h"
#include "core/temporal/temporal_network.h"

namespace tandem::process {

// A task's token in a PlanNetwork.
struct PlannedTask {
  temporal::TimePoint start = temporal::kOrigin;
  temporal::TimePoint end = temporal::kOrigin;
  std::string worker_id;
  model::TaskDuration duration;  // the worker's, from the model
  model::TimeInterval bounds;    // the duration the network allows it (the view's reading of `duration`)
  bool contingent = false;       // its end is observed, not chosen
};

struct PlanNetwork {
  temporal::TemporalNetwork network;
  std::map<std::string, PlannedTask> tasks;             // by task id
  std::map<std::string, std::vector<std::string>> sequences;  // worker id -> its task ids, in order
  // Task-level precedences, blocking pairs' orders among them: after task id -> (before task id, min gap).
  std::map<std::string, std::vector<std::pair<std::string, double>>> predecessors;
};

struct PlanNetworkOptions {
  // Nominal durations, every worker controllable (the FIXED_DURATION baseline's view).
  bool fixed_durations = false;
  // Also constrain each token's start to the window the plan states (the checker's reading of a plan).
  bool plan_windows = false;
  // The schedule a fixed-duration plan states, held as a dispatcher of timed actions holds it (the
  // FIXED_DURATION baseline in execution): each task starts no earlier than its start in the plan's
  // schedule (every task at its nominal duration, as early as possible) and ends no later than its end
  // there. A worker may end early, its next task still waiting for its own start; not late. Durations
  // [0, nominal], every worker controllable.
  bool held_schedule = false;
  // No task but those under way (model.running) starts before this time, s: a plan made while the process
  // runs exists only once it is planned. A held schedule moves by as much.
  double release_s = 0.0;
  // Windows and horizons are widened by this slack, seconds.
  double tolerance = 1e-6;
};

// FAILED_PRECONDITION naming the worker, task or constraint when the timelines do not make a plan of the
// model: an unknown worker or task, a task done by a worker not allowed to, twice or by nobody, or a
// constraint the network cannot take.
absl::StatusOr<PlanNetwork> BuildPlanNetwork(const model::ProcessModel& model, const model::ProcessPlan& plan,
                                             const PlanNetworkOptions& options = {});

}  // namespace tandem::process
