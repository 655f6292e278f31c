#pragma once
// Plain domain types of a collaborative process: workers, production targets, tasks with per-worker
// uncertain durations, precedences, synergy between concurrent tasks and a maximum process time. Times in
// seconds from the start of the process. The timeline planner compiles this into state variables and
// synchronization rules; nothing here knows about the search.

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/model/controllability.h"

namespace tandem::model {

enum class WorkerKind { kUnspecified, kHuman, kRobot };

std::string_view ToString(WorkerKind kind);

struct Worker {
  std::string id;
  WorkerKind kind = WorkerKind::kUnspecified;
  // kUnspecified means the kind's default: robots partially controllable, humans uncontrollable.
  Controllability controllability = Controllability::kUnspecified;
};

// The worker's controllability, with the kind's default filled in.
Controllability EffectiveControllability(const Worker& worker);

// A worker's duration for a task: [nominal - delta, nominal + delta].
struct TaskDuration {
  std::string worker_id;
  double nominal_s = 0.0;
  double delta_s = 0.0;
  double min_s() const { return nominal_s - delta_s; }
  double max_s() const { return nominal_s + delta_s; }
};

// An elementary task; the workers listed in `durations` may do it (the allocation function F).
struct Task {
  std::string id;
  std::vector<TaskDuration> durations;
};

// A production target, done when all its tasks are.
struct Target {
  std::string id;
  std::vector<std::string> task_ids;
};

// `after` (a task or target) starts at least min_gap_s after `before` (a task or target) ends.
struct Precedence {
  std::string before;
  std::string after;
  double min_gap_s = 0.0;
};

// Extra duration when a robot task and a human task run at the same time (s_ij of the paper). A blocking
// entry is a pair that cannot run at the same time at all (the human's reach leaves the robot no way to its
// goals): a plan orders the two, one ending before the other starts, and extra_s is only what an overlap
// would have cost in waiting.
struct SynergyEntry {
  std::string robot_task_id;
  std::string human_task_id;
  double extra_s = 0.0;
  bool blocking = false;
};

// A task already under way when the process is (re)planned, e.g. by the executive: it stays with its
// worker, before that worker's other tasks. Its durations list that worker alone, with what is left.
struct RunningTask {
  std::string task_id;
  std::string worker_id;
};

// A task that may start no earlier than this, seconds from the process's start: what a precedence's gap
// after a task already done leaves of it when the process is replanned.
struct Release {
  std::string task_id;
  double earliest_start_s = 0.0;
};

struct ProcessModel {
  std::string name;
  std::vector<Worker> workers;
  std::vector<Target> targets;
  std::vector<Task> tasks;
  std::vector<Precedence> precedences;
  std::vector<SynergyEntry> synergy;
  double max_process_time_s = 0.0;  // 0: no bound
  std::vector<RunningTask> running;
  std::vector<Release> releases;  // at most one per task
};

// The precedences between tasks: a precedence of a target holds for each of its tasks. Assumes known ids.
std::vector<Precedence> TaskPrecedences(const ProcessModel& model);

// What the precedences' gaps after tasks already done leave when the rest of a process is planned from
// `now_s`: for each later task still to start, a release at the latest end of its gaps (after `ended_at`,
// task id -> its end), counted from now; gaps that have passed leave none. `still_to_start` says which
// later tasks count.
std::vector<Release> ReleasesAfterDoneTasks(const std::vector<Precedence>& task_precedences,
                                            const std::map<std::string, double>& ended_at,
                                            const std::function<bool(const std::string&)>& still_to_start,
                                            double now_s);

// A closed interval of times, seconds.
struct TimeInterval {
  double lower_s = 0.0;
  double upper_s = 0.0;
};

// A token of a flexible timeline: a task (or target) held over flexible start and end windows.
struct PlannedToken {
  std::string value;
  TimeInterval start;
  TimeInterval end;
  TimeInterval duration;
  Controllability controllability = Controllability::kUnspecified;
  // When the executive would start and end it: as early as possible, every task at its nominal duration.
  double expected_start_s = 0.0;
  double expected_end_s = 0.0;
};

// The flexible timeline of one state variable: the production, a target, or a worker's behaviour.
struct PlannedTimeline {
  std::string state_variable;
  std::string worker_id;  // set for a worker's behaviour
  std::vector<PlannedToken> tokens;  // in start order
};

// A process plan: one flexible timeline per state variable, and its objective values.
struct ProcessPlan {
  std::vector<PlannedTimeline> timelines;
  double makespan_s = 0.0;  // expected process time f_d
  double synergy_s = 0.0;   // f_s
};

}  // namespace tandem::model
