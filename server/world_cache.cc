#include "server/world_cache.h"

#include <algorithm>

#include "core/collision/allowed_collision_sampling.h"

namespace tandem::server {

WorldCache::WorldCache(const robot::RobotModel& robot, WorldCacheOptions options) : robot_(robot), options_(options) {}

absl::StatusOr<std::shared_ptr<const collision::AllowedCollisionMatrix>> WorldCache::Acm(const model::Scene& scene,
                                                                                        const Termination& termination) {
  model::Fixtures fixtures = model::FixturesOf(scene);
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

std::shared_ptr<const collision::CollisionWorld> WorldCache::TakeUpLocked(const Contents& contents) {
  const auto it = std::find_if(worlds_.begin(), worlds_.end(), [&](const auto& w) { return w.first == contents; });
  if (it == worlds_.end()) return nullptr;
  worlds_.splice(worlds_.begin(), worlds_, it);
  return worlds_.front().second;
}

absl::StatusOr<std::shared_ptr<const collision::CollisionWorld>> WorldCache::World(const model::Scene& scene,
                                                                                   const Termination& termination) {
  Contents contents{model::FixturesOf(scene), scene.objects};
  {
    std::lock_guard lock(mutex_);
    if (auto kept = TakeUpLocked(contents)) {
      hits_.fetch_add(1, std::memory_order_relaxed);
      return kept;
    }
  }
  misses_.fetch_add(1, std::memory_order_relaxed);
  auto acm = Acm(scene, termination);
  if (!acm.ok()) return acm.status();
  auto world = collision::CollisionWorld::Create(robot_, scene, **acm);
  if (!world.ok()) return world.status();
  std::lock_guard lock(mutex_);
  if (auto kept = TakeUpLocked(contents)) return kept;  // another caller built it first: theirs is kept
  worlds_.emplace_front(std::move(contents), *world);
  while (static_cast<int>(worlds_.size()) > std::max(1, options_.worlds)) worlds_.pop_back();
  return *world;
}

}  // namespace tandem::server
