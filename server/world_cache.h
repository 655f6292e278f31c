#pragma once
// The collision world of the stored scene, rebuilt (with its allowed-collision matrix) when the scene's
// version changes and shared read-only by every call that checks against it.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>

#include "absl/status/statusor.h"
#include "core/collision/collision_world.h"
#include "core/model/scene.h"
#include "core/robot/robot_model.h"

namespace tandem::server {

class WorldCache {
 public:
  explicit WorldCache(const robot::RobotModel& robot) : robot_(robot) {}

  // The world of `scene` (the store's current one, whose version keys the cache).
  absl::StatusOr<std::shared_ptr<const collision::CollisionWorld>> World(const model::Scene& scene);

  // Calls answered from the cache, and calls that built a world (for the metrics).
  std::uint64_t hits() const { return hits_.load(std::memory_order_relaxed); }
  std::uint64_t misses() const { return misses_.load(std::memory_order_relaxed); }

 private:
  const robot::RobotModel& robot_;
  std::mutex mutex_;
  std::shared_ptr<const collision::CollisionWorld> world_;
  std::int64_t version_ = -1;
  std::atomic<std::uint64_t> hits_{0};
  std::atomic<std::uint64_t> misses_{0};
};

}  // namespace tandem::server
