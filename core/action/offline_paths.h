#pragma once
// The pre-computed baseline's offline phase (the paper's Section on Experiment 2, after Pellegrinelli et
// al.: "motion plans from and to each point are computed offline"): for the cell as set up, one key
// configuration per point and the paths between the points a mosaic can need, planned once and stored in a
// PathCache:
//   - at each cube the robot may take: home -> approach, approach -> grasp -> retreat, retreat -> the
//     approach of every slot the cube fits;
//   - at each slot, for each grasp a cube may arrive in: approach -> place -> retreat, retreat -> the
//     approach of every cube, retreat -> home.
// A key configuration is the goal nearest to home (approaches) or to the key configuration before it in the
// action (the grasp, the place and the retreats), among the goals goal generation gives with the safety
// margin and without the human. With b slots and as many cubes that is about 2 b^2 paths, the paper's
// offline bound of 2 tau_max b^2.

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/action/action_model.h"
#include "core/action/path_cache.h"
#include "core/common/termination.h"
#include "core/model/scene.h"
#include "core/motion/multi_goal_planner.h"
#include "core/robot/inverse_kinematics.h"

namespace tandem::action {

struct OfflinePhaseOptions {
  motion::MovementPlanningOptions movement;  // per path, as online
  double movement_budget_s = 1.0;            // per path, s; > 0
  collision::SafetyMargin safety;            // as online
  // Only the cubes with all the tags of one of these sets, and the slots they fit, take part (e.g. the
  // colours the robot may handle); empty: every free cube that fits some empty slot.
  std::vector<model::Tags> tags;
};

struct OfflinePhaseReport {
  int cubes = 0;             // keyed cubes
  int slot_points = 0;       // keyed (slot, grasp) points
  int paths = 0;             // paths the phase needs
  int planned = 0;           // of them planned by this call (the others were stored before)
  int failures = 0;          // planned without a solution within the budget
  int straight = 0;          // planned as one straight segment
  double planning_time_s = 0.0;  // of the paths planned by this call
  double time_s = 0.0;           // the whole call, goal generation included
};

// Runs the offline phase into `cache` (made on the world of `scene`) from `home`, unless one ran to its end
// on it before (then it returns at once with an empty report). Stopped by `termination` (its deadline,
// cancellation, and iteration cap per path), it keeps what it stored: the next call goes on from there.
// Errors: DEADLINE_EXCEEDED or CANCELLED with the paths planned so far; INVALID_ARGUMENT for a budget out of
// range or a home of the wrong size; goal generation's and the planner's errors as they come.
absl::StatusOr<OfflinePhaseReport> PrecomputePaths(PathCache& cache, const model::Scene& scene,
                                                   const robot::InverseKinematics& ik, const ActionModel& action,
                                                   const std::vector<double>& home, const OfflinePhaseOptions& options,
                                                   const Termination& termination);

}  // namespace tandem::action
