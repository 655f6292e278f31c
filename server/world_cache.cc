#include "server/world_cache.h"

#include <algorithm>

#include "core/collision/allowed_collision_sampling.h"

namespace tandem::server {

WorldCache::WorldCache(const robot::RobotModel& robot, WorldCacheOptions options)
    : robot_(robot), options_(std::move(options)) {}

absl::StatusOr<std::shared_ptr<const collision::AllowedCollisionMatrix>> WorldCache::Acm(const model::Scene& scene,
                                                                                        const Termination& termination) {
  Fixtures fixtures{scene.robot_base, scene.obstacles};
  {
    std::lock_guard lock(mutex_);
    if (acm_ && acm_fixtures_ == fixtures) return acm_;
  }
  acm_samplings_.fetch_add(1, std::memory_order_relaxed);
  auto acm = collision::ComputeAllowedCollisionMatrix(robot_, scene, {options_.acm_samples, 1}, termination);
  if (!acm.ok()) return acm.status();
  auto shared = std::make_shared<const collision::AllowedCollisionMatrix>(*std::move(acm));
  std::lock_guard lock(mutex_);
  acm_fixtures_ = std::move(fixtures);
  acm_ = shared;
  return shared;
}

absl::StatusOr<std::shared_ptr<const collision::CollisionWorld>> WorldCache::World(const model::Scene& scene,
                                                                                   const Termination& termination) {
  Contents contents{{scene.robot_base, scene.obstacles}, scene.objects};
  {
    std::lock_guard lock(mutex_);
    const auto it = std::find_if(worlds_.begin(), worlds_.end(), [&](const auto& w) { return w.first == contents; });
    if (it != worlds_.end()) {
      worlds_.splice(worlds_.begin(), worlds_, it);
      hits_.fetch_add(1, std::memory_order_relaxed);
      return worlds_.front().second;
    }
  }
  misses_.fetch_add(1, std::memory_order_relaxed);
  auto acm = Acm(scene, termination);
  if (!acm.ok()) return acm.status();
  auto world = collision::CollisionWorld::Create(robot_, scene, **acm);
  if (!world.ok()) return world.status();
  std::lock_guard lock(mutex_);
  const auto it = std::find_if(worlds_.begin(), worlds_.end(), [&](const auto& w) { return w.first == contents; });
  if (it != worlds_.end()) {
    worlds_.splice(worlds_.begin(), worlds_, it);  // another caller built it first: theirs is kept
    return worlds_.front().second;
  }
  worlds_.emplace_front(std::move(contents), *world);
  while (static_cast<int>(worlds_.size()) > std::max(1, options_.worlds)) worlds_.pop_back();
  return *world;
}

}  // namespace tandem::server
