#pragma once
// One pick-and-place as its callers ask for it (the service's PlanAction, the executive's robot tasks): the
// planning policy they share lives here, so that each of them only converts its own input.
// - The start is the given configuration or the scene's stored one, checked against the robot.
// - The human is kept clear of as HumanForPlanning poses it (absent, standing, or reaching for a slot).
// - Goals: every object, grasp and track sample, each arm posture at its turn copy nearest to the start
//   (all ±2π copies are ~30x more goals, most of them far away); the movement planner keeps the nearest
//   per movement. No cap by (object, grasp): it could drop the pick right below the chosen pre-pick.

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/action/action_planner.h"
#include "core/action/human_posture.h"
#include "core/action/path_cache.h"
#include "core/common/termination.h"
#include "core/model/scene.h"

namespace tandem::action {

struct PickAndPlaceRequest {
  ObjectSelector object;                     // tags or an id; at least one
  std::string slot_label;                    // the slot to fill
  std::optional<model::RobotConfiguration> start;  // nullopt: the scene's stored configuration
  HumanPresence human;
  ActionStrategy strategy = ActionStrategy::kMultiGoal;
  double movement_budget_s = 1.0;  // per movement; in (0, kMaxMovementBudgetS]
  std::uint64_t seed = 1;          // > 0
  // Planner iterations per movement at most (Termination::max_iterations); 0: no cap. <= kMaxIterations.
  std::int64_t max_iterations = 0;
  // The clearance kept (ActionPlanningOptions::safety).
  collision::SafetyMargin safety = ActionPlanningOptions{}.safety;
};

inline constexpr double kMaxMovementBudgetS = 600.0;
inline constexpr std::int64_t kMaxIterations = 1000000;

// Plans `request` in `scene` on `world` (built on that scene) within `termination`. INVALID_ARGUMENT naming
// the field for an empty slot label or selector, tags out of their rules, a budget out of range, a start
// the robot cannot take; kPrecomputed needs `path_cache`, and first runs its offline phase from the scene's
// stored configuration unless one ran to its end on it (PrecomputePaths, within `termination`: its
// DEADLINE_EXCEEDED tells the progress, and the next call goes on from there). FAILED_PRECONDITION for human.absent in a scene
// that is not guarded: unless a fence keeps people out, the robot keeps clear of the mannequin. Otherwise
// PlanAction's errors.
absl::StatusOr<ActionPlan> PlanPickAndPlace(const model::Scene& scene,
                                            const std::shared_ptr<const collision::CollisionWorld>& world,
                                            const robot::InverseKinematics& ik, const PickAndPlaceRequest& request,
                                            PathCache* path_cache, const Termination& termination);

// The pre-computed baseline's path cache for the cell as it is set up: made on the scene of its first use,
// kept while the cell's fixtures (obstacles, robot base) stay as they were then, replaced when they change.
// Objects moving and the human are what the baseline is blind to; the fixtures are what it was computed for.
class PathCacheForFixtures {
 public:
  explicit PathCacheForFixtures(std::size_t max_paths = kDefaultMaxCachedPaths) : max_paths_(max_paths) {}

  // The cache for `scene`'s fixtures; `world` is the scene's, used when a new cache is made. Callers keep
  // the returned cache for their call, even if it is replaced meanwhile.
  std::shared_ptr<PathCache> For(const model::Scene& scene, std::shared_ptr<const collision::CollisionWorld> world);
  // Hits, misses and evictions of every cache this made (the current one and those it replaced), and the
  // paths the current one stores.
  PathCacheStatistics statistics() const;

 private:
  const std::size_t max_paths_;
  mutable std::mutex mutex_;
  std::shared_ptr<PathCache> cache_;
  model::Fixtures fixtures_;
  PathCacheStatistics retired_;  // of the caches replaced
};

}  // namespace tandem::action
