#include "server/world_cache.h"

#include "core/collision/allowed_collision_sampling.h"

namespace tandem::server {
namespace {

// Random configurations the allowed-collision matrix is sampled from, per scene version.
constexpr int kAcmSamples = 2000;

}  // namespace

absl::StatusOr<std::shared_ptr<const collision::CollisionWorld>> WorldCache::World(const model::Scene& scene) {
  std::lock_guard lock(mutex_);
  if (world_ && version_ == scene.version) {
    hits_.fetch_add(1, std::memory_order_relaxed);
    return world_;
  }
  misses_.fetch_add(1, std::memory_order_relaxed);
  auto acm = collision::ComputeAllowedCollisionMatrix(robot_, scene, {kAcmSamples, 1});
  if (!acm.ok()) return acm.status();
  auto world = collision::CollisionWorld::Create(robot_, scene, *acm);
  if (!world.ok()) return world.status();
  world_ = *world;
  version_ = scene.version;
  return world_;
}

}  // namespace tandem::server
