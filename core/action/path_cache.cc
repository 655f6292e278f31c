#include "core/action/path_cache.h"

#include <algorithm>
#include <utility>
#include <variant>

namespace tandem::action {

PathCache::PathCache(std::shared_ptr<const collision::CollisionWorld> world, std::size_t max_paths)
    : world_(std::move(world)), max_paths_(std::max<std::size_t>(1, max_paths)) {}

PathCache::PathKey PathCache::KeyOf(const PathQuery& query) {
  model::Vector3 size{-1, -1, -1};  // nothing carried
  if (query.carried) {
    if (const auto* box = std::get_if<model::Box>(&query.carried->shape)) size = box->size;
  }
  return {query.from, query.to, size.x, size.y, size.z, query.carried ? query.carried_grasp : -1};
}

std::optional<motion::MovementResult> PathCache::Find(const PathQuery& query) {
  const PathKey key = KeyOf(query);
  std::lock_guard lock(mutex_);
  const auto it = paths_.find(key);
  if (it == paths_.end()) {
    ++statistics_.misses;
    return std::nullopt;
  }
  ++statistics_.hits;
  recency_.splice(recency_.begin(), recency_, it->second.second);
  return it->second.first;
}

bool PathCache::Contains(const PathQuery& query) const {
  std::lock_guard lock(mutex_);
  return paths_.count(KeyOf(query)) > 0;
}

void PathCache::Store(const PathQuery& query, motion::MovementResult path) {
  PathKey key = KeyOf(query);
  std::lock_guard lock(mutex_);
  if (const auto it = paths_.find(key); it != paths_.end()) {
    it->second.first = std::move(path);
    recency_.splice(recency_.begin(), recency_, it->second.second);
    return;
  }
  recency_.push_front(key);
  paths_.emplace(std::move(key), std::make_pair(std::move(path), recency_.begin()));
  while (paths_.size() > max_paths_) {
    paths_.erase(recency_.back());
    recency_.pop_back();
    ++statistics_.evictions;
  }
  statistics_.paths = static_cast<int64_t>(paths_.size());
}

void PathCache::CountFallback() {
  std::lock_guard lock(mutex_);
  ++statistics_.fallbacks;
}

void PathCache::CountOfflinePhase(int64_t paths, int64_t failures, double time_s) {
  std::lock_guard lock(mutex_);
  statistics_.offline_paths += paths;
  statistics_.offline_failures += failures;
  statistics_.offline_planning_time_s += time_s;
}

std::optional<KeyConfiguration> PathCache::Key(const KeyPoint& point) const {
  std::lock_guard lock(mutex_);
  const auto it = keys_.find(point);
  if (it == keys_.end()) return std::nullopt;
  return it->second;
}

void PathCache::SetKey(const KeyPoint& point, KeyConfiguration key) {
  std::lock_guard lock(mutex_);
  keys_[point] = std::move(key);
}

bool PathCache::complete() const {
  std::lock_guard lock(mutex_);
  return complete_;
}

void PathCache::MarkComplete() {
  std::lock_guard lock(mutex_);
  complete_ = true;
}

PathCacheStatistics PathCache::statistics() const {
  std::lock_guard lock(mutex_);
  return statistics_;
}

}  // namespace tandem::action
