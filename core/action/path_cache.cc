#include "core/action/path_cache.h"

#include <chrono>
#include <utility>

#include "core/collision/collision_checker.h"

namespace tandem::action {

PathCache::PathCache(std::shared_ptr<const collision::CollisionWorld> world) : world_(std::move(world)) {}

PathCache::Key PathCache::KeyOf(const PathQuery& query) {
  return {query.from, query.to, query.carried ? query.carried->id : std::string(), query.carried ? query.carried_grasp : -1,
          query.allowed_objects};
}

absl::StatusOr<CachedPath> PathCache::Path(const PathQuery& query, const motion::MovementPlanningOptions& options,
                                           const Termination& termination) {
  const Key key = KeyOf(query);
  {
    std::lock_guard lock(mutex_);
    if (const auto it = paths_.find(key); it != paths_.end()) {
      ++statistics_.hits;
      return CachedPath{it->second, true};
    }
  }
  collision::CollisionChecker checker(world_);
  if (auto s = checker.SetAllowedObjects(query.allowed_objects); !s.ok()) return s;
  if (query.carried) {
    if (auto s = checker.Attach(*query.carried); !s.ok()) return s;
  }
  auto planned = motion::PlanToGoalSet(checker, query.from, {query.to}, options, termination);
  if (!planned.ok()) return planned.status();
  std::lock_guard lock(mutex_);
  ++statistics_.misses;
  statistics_.offline_planning_time_s += planned->planning_time_s;
  if (planned->status == motion::MovementStatus::kExactSolution) {
    if (paths_.emplace(key, *planned).second) ++statistics_.paths;
  }
  return CachedPath{*std::move(planned), false};
}

PathCacheStatistics PathCache::statistics() const {
  std::lock_guard lock(mutex_);
  return statistics_;
}

}  // namespace tandem::action
