#include "core/action/pick_and_place.h"

#include <algorithm>
#include <cmath>

#include "core/action/offline_paths.h"
#include "core/common/str_cat.h"
#include "core/model/scene_validation.h"
#include "core/robot/joint_vector.h"

namespace tandem::action {

absl::StatusOr<ActionPlan> PlanPickAndPlace(const model::Scene& scene,
                                            const std::shared_ptr<const collision::CollisionWorld>& world,
                                            const robot::InverseKinematics& ik, const PickAndPlaceRequest& request,
                                            PathCache* path_cache, const Termination& termination) {
  if (request.slot_label.empty()) return absl::InvalidArgumentError("slot_label: must name the target slot");
  if (auto s = model::ValidateTags(request.object.tags, "object.tags"); !s.ok()) return s;
  if (request.object.tags.empty() && request.object.object_id.empty()) {
    return absl::InvalidArgumentError("object: give tags (e.g. color=blue) or an object_id");
  }
  if (!std::isfinite(request.movement_budget_s) || request.movement_budget_s <= 0.0 ||
      request.movement_budget_s > kMaxMovementBudgetS) {
    return absl::InvalidArgumentError(
        StrCat("time_budget_s: ", request.movement_budget_s, " must be in (0, ", kMaxMovementBudgetS, "] s"));
  }
  if (request.max_iterations < 0 || request.max_iterations > kMaxIterations) {
    return absl::InvalidArgumentError(StrCat("max_iterations: ", request.max_iterations, " must be in [0, ", kMaxIterations, "]"));
  }
  if (request.strategy == ActionStrategy::kPrecomputed && path_cache == nullptr) {
    return absl::InvalidArgumentError("strategy precomputed needs the cell's path cache");
  }
  absl::StatusOr<std::vector<double>> start =
      robot::JointVector(world->robot(), request.start.value_or(scene.robot), request.start ? "start" : "stored robot configuration");
  if (!start.ok()) return start.status();
  auto human = HumanForPlanning(request.human, scene, world, *start, request.safety);
  if (!human.ok()) return human.status();
  if (request.human.absent && !scene.guarded) {
    return absl::FailedPreconditionError(
        "human.absent: the cell is not guarded (scene.guarded is false), so someone may be inside: the robot "
        "keeps clear of the human; import the scene with guarded true where a fence and interlock keep people out");
  }

  ActionPlanningOptions options;
  options.strategy = request.strategy;
  options.human = *std::move(human);
  options.path_cache = path_cache;
  options.goals.turn_copies = robot::TurnCopies::kNearest;
  options.movement_budget_s = request.movement_budget_s;
  options.movement.seed = request.seed == 0 ? 1 : request.seed;
  options.safety = request.safety;
  Termination capped = termination;
  if (request.max_iterations > 0) capped.max_iterations = std::min(capped.max_iterations, request.max_iterations);
  if (request.strategy == ActionStrategy::kPrecomputed && !path_cache->complete()) {
    // The offline phase, for the cell as first seen, from its stored configuration.
    absl::StatusOr<std::vector<double>> home = robot::JointVector(world->robot(), scene.robot, "stored robot configuration");
    if (!home.ok()) return home.status();
    OfflinePhaseOptions offline;
    offline.movement = options.movement;
    offline.movement_budget_s = options.movement_budget_s;
    offline.safety = options.safety;
    auto phase = PrecomputePaths(*path_cache, scene, ik, PickAndPlace(), *home, offline, capped);
    if (!phase.ok()) return phase.status();
  }
  return PlanAction(scene, world, ik, PickAndPlace(), request.object, request.slot_label, *start, options, capped);
}

namespace {

// Adds what `more` counted (hits, misses, evictions, planning time) to `total`; stored paths are a level,
// not a count, and stay as they are.
void AddCounts(PathCacheStatistics& total, const PathCacheStatistics& more) {
  total.hits += more.hits;
  total.misses += more.misses;
  total.fallbacks += more.fallbacks;
  total.evictions += more.evictions;
  total.offline_paths += more.offline_paths;
  total.offline_failures += more.offline_failures;
  total.offline_planning_time_s += more.offline_planning_time_s;
}

}  // namespace

std::shared_ptr<PathCache> PathCacheForFixtures::For(const model::Scene& scene,
                                                     std::shared_ptr<const collision::CollisionWorld> world) {
  model::Fixtures fixtures = model::FixturesOf(scene);
  std::lock_guard lock(mutex_);
  if (!cache_ || !(fixtures_ == fixtures)) {
    if (cache_) AddCounts(retired_, cache_->statistics());
    cache_ = std::make_shared<PathCache>(std::move(world), max_paths_);
    fixtures_ = std::move(fixtures);
  }
  return cache_;
}

PathCacheStatistics PathCacheForFixtures::statistics() const {
  std::lock_guard lock(mutex_);
  PathCacheStatistics total = retired_;
  if (cache_) {
    const PathCacheStatistics current = cache_->statistics();
    AddCounts(total, current);
    total.paths = current.paths;
  }
  return total;
}

}  // namespace tandem::action
