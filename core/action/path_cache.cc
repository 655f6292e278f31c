#include "core/action/path_cache.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "core/collision/collision_checker.h"

namespace tandem::action {

PathCache::PathCache(std::shared_ptr<const collision::CollisionWorld> world, std::size_t max_paths)
    : world_(std::move(world)), max_paths_(std::max<std::size_t>(1, max_paths)) {}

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
      recency_.splice(recency_.begin(), recency_, it->second.second);
      return CachedPath{it->second.first, true};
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
  if (planned->status == motion::MovementStatus::kExactSolution && !paths_.count(key)) {
    recency_.push_front(key);
    paths_.emplace(key, std::make_pair(*planned, recency_.begin()));
    while (paths_.size() > max_paths_) {
      paths_.erase(recency_.back());
      recency_.pop_back();
      ++statistics_.evictions;
    }
    statistics_.paths = static_cast<int64_t>(paths_.size());
  }
  return CachedPath{*std::move(planned), false};
}

PathCacheStatistics PathCache::statistics() const {
  std::lock_guard lock(mutex_);
  return statistics_;
}

}  // namespace tandem::action
