#pragma once
// The robot's task durations and its interference with the human, estimated by planning, as the paper does
// after Pellegrinelli et al. 2018 (§V-A): each robot task's action is planned by the action planner on the
// stored scene from representative starts, played through the cell's speed-and-separation monitor beside
// the human standing idle (its duration samples), beside the human at work (one task after another, as
// the cell's human works beside the robot: the nominal duration), and beside each human task the mannequin
// may do meanwhile (the synergy s_ij: the extra time monitoring costs the robot's action). A plan built on
// these durations promises what the cell keeps without calibration runs.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/cell/human_motion.h"
#include "core/cell/separation_monitor.h"
#include "core/cell/trajectory_playback.h"
#include "core/collision/collision_world.h"
#include "core/common/termination.h"
#include "core/model/process_model.h"
#include "core/model/scene.h"
#include "core/robot/inverse_kinematics.h"

namespace tandem::cell {

struct DurationEstimateOptions {
  // Samples per robot task: one from the stored configuration, the others from where other robot tasks
  // end, each with a seeded share of the matching cubes taken already (the supply empties as the mosaic
  // fills); the last planned around the mannequin reaching for the slot of a human task that interferes,
  // as the executive plans beside a human at work. In [1, 16].
  int samples_per_task = 4;
  // The bound's margin beyond the samples: the larger of this fraction of the longest sample and
  // min_margin_s.
  double margin_fraction = 0.10;
  double min_margin_s = 0.25;
  // How many human tasks one robot task may overlap in execution, each adding up to its worst s_ij to the
  // bound: two for a mosaic, whose robot tasks are shorter than the human's. In [0, 8].
  int overlapped_human_tasks = 2;
  // Each sample is also played beside the human at work this many times: human tasks one after another,
  // drawn from those that may overlap it (seeded), the first already under way by a drawn share. In [1, 8].
  int at_work_draws_per_sample = 2;
  // The bound's top reaches the mean at work plus this many standard deviations of the durations at work
  // (or the longest, if more): a few draws seldom see the tail. In [0, 10].
  double at_work_sigmas = 3.0;
  // The planner's work per movement: a cap (deterministic for a seed) within a time budget.
  std::int64_t max_iterations_per_movement = 2000;
  double movement_budget_s = 2.0;
  std::uint64_t seed = 1;
  // Of the monitored playback: twice the cell's step, the resolution of min_synergy_s, at half the cost.
  double step_s = 0.1;
  double min_synergy_s = 0.1;    // extra time below this is no synergy entry (one step's resolution)
  int threads = 2;               // in [1, 16]
  HumanMotionOptions human;
  // The mannequin's pace: each human task's motion takes this multiple of the model's nominal duration, as
  // the cell's person does (process::HumanPace); in [process::kMinHumanPace, process::kMaxHumanPace].
  double human_pace = 1.0;
};

// INVALID_ARGUMENT naming the option for a value out of its range.
absl::Status ValidateDurationEstimateOptions(const DurationEstimateOptions& options);

// One robot task's estimate: what its samples took beside the idle human and beside the human at work,
// and the duration the plan gets, nominal +- delta: the mean at work, within a bound that contains every
// sample, idle with the margin and the interference of the human tasks it may overlap, and at work with
// the margin and the tail of their spread (at_work_sigmas).
struct RobotTaskEstimate {
  std::string task_id;
  std::vector<double> samples_s;
  // The samples beside the human at work, at_work_draws_per_sample for each planned sample.
  std::vector<double> at_work_samples_s;
  double nominal_s = 0.0;
  double delta_s = 0.0;
  // The most that one human task beside it adds (the largest s_ij of this task), seconds.
  double worst_interference_s = 0.0;
  // What the human at work beside it adds on average: the mean at work less the mean idle sample. The
  // human of a cell works beside the robot nearly all the time, and a robot task overlaps one human task
  // or two, each partly.
  double expected_interference_s = 0.0;
  // Human tasks whose reach blocks its placing configurations: beside one of them the action cannot be
  // planned and the robot waits for it to end. Their synergy entries are that wait (the human task's
  // duration), the planner's cost of the overlap, and no part of the robot's duration bound.
  int blocking_human_tasks = 0;
};

struct DurationEstimate {
  std::vector<RobotTaskEstimate> robot_tasks;  // in the model's task order
  std::vector<model::SynergyEntry> synergy;
  // Robot tasks no sample could be planned for: the robot cannot do them in this cell.
  std::vector<std::string> unplannable_tasks;
  int actions_planned = 0;
  double computation_s = 0.0;
};

// Called after each robot task's samples are in: tasks done, tasks in all, the one just done. Calls come
// one at a time, from the estimator's threads, `done` rising by one, and none after the estimate returns.
using EstimateProgress = std::function<void(int done, int total, const std::string& task_id)>;

// The estimate for `model`'s robot tasks that are mosaic pick-and-places (PickPlace_<slot>) of `scene`,
// beside its human tasks (the cube the cell's human takes, in the model's nominal duration). `world` is
// the scene's collision world; `robot` and `ik` the cell's robot. The scene's separation monitoring
// slows the robot. INVALID_ARGUMENT for bad options or a robot task that is no pick-and-place into a slot
// of the scene; DEADLINE_EXCEEDED or CANCELLED from `termination` (nothing half-made is returned); the
// monitor's and the scene's errors.
absl::StatusOr<DurationEstimate> EstimateRobotDurations(const model::Scene& scene,
                                                        std::shared_ptr<const collision::CollisionWorld> world,
                                                        const robot::RobotModel& robot, const robot::InverseKinematics& ik,
                                                        const model::ProcessModel& model,
                                                        const DurationEstimateOptions& options,
                                                        const Termination& termination, const EstimateProgress& progress = {});

// A digest of what an estimate depends on: the cell's robot (its joints, limits and collision geometry),
// the scene's fixtures, robot base, cubes, slots, the human's place and the separation monitoring, and the
// options. The robot's stored configuration is left out: the estimate stands for wherever the robot may
// be when a task begins. Equal digests, equal estimates.
std::string EstimateDigest(const model::Scene& scene, const robot::RobotModel& robot,
                           const DurationEstimateOptions& options);

// `model` with the estimate's robot durations and synergy in place of its own. A robot task the estimate
// found unplannable loses its robot duration (left to a human if one may do it); FAILED_PRECONDITION
// naming the task when no worker is left for it, and then `model` is unchanged.
absl::Status ApplyDurationEstimate(const DurationEstimate& estimate, model::ProcessModel& model);

// A robot action played back from `start` beside `human` (nullptr: the human standing idle at `home`), both
// starting at once, each step scaled by `monitor`: how long it takes, seconds; +infinity past `limit_s`.
struct RobotTaskAction {
  std::string task_id;
  TrajectoryPlayback playback;
  std::vector<double> start;
};
double MonitoredDuration(SeparationMonitor& monitor, const RobotTaskAction& robot, const HumanTaskMotion* human,
                         const model::HumanState& home, const HumanMotionOptions& human_options, double step_s,
                         double limit_s);

// A human task in a sequence the human works through, starting `start_s` after the robot's action (less
// than 0: under way already).
struct ScheduledHumanTask {
  double start_s = 0.0;
  const HumanTaskMotion* motion = nullptr;
};
// The same beside the human working through `human` (ordered by start, not overlapping), idle at `home`
// before, between and after its tasks.
double MonitoredDuration(SeparationMonitor& monitor, const RobotTaskAction& robot,
                         std::span<const ScheduledHumanTask> human, const model::HumanState& home,
                         const HumanMotionOptions& human_options, double step_s, double limit_s);

}  // namespace tandem::cell
