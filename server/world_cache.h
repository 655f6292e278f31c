#pragma once
// The collision worlds of the stored scene, shared read-only by every call that checks against them. Each
// state has its own grain:
// - the allowed-collision matrix depends on the robot and the fixtures alone (robot base and obstacles),
//   so it is sampled again only when a fixture changes, not when a cube, the robot's joints or the human
//   move (a new scene version each);
// - a world depends on the fixtures and the objects (cubes), not on the robot's joints or the human: it
//   is keyed by those, so that a version that moved only the robot or the human reuses it; the last few
//   are kept, so that calls on two versions (a plan on the version it read while the scene moves on) do
//   not rebuild each other's.
// Building happens outside the cache's lock and honours the caller's termination; two callers missing
// the same world both build it and the first to finish is kept.

#include <atomic>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/collision/allowed_collision_matrix.h"
#include "core/collision/allowed_collision_sampling.h"
#include "core/collision/collision_world.h"
#include "core/common/termination.h"
#include "core/model/scene.h"
#include "core/robot/robot_model.h"

namespace tandem::server {

struct WorldCacheOptions {
  int worlds = 4;           // worlds kept, the most recently used
  int acm_samples = collision::kCellAcmSamples;   // random configurations the allowed-collision matrix is sampled from
};

class WorldCache {
 public:
  explicit WorldCache(const robot::RobotModel& robot, WorldCacheOptions options = {});

  // The world of `scene`. CANCELLED or DEADLINE_EXCEEDED when `termination` stops a build; nothing is
  // cached then.
  absl::StatusOr<std::shared_ptr<const collision::CollisionWorld>> World(const model::Scene& scene,
                                                                         const Termination& termination = {});

  // Calls answered from the cache, calls that built a world, and the matrices sampled (for the metrics).
  std::uint64_t hits() const { return hits_.load(std::memory_order_relaxed); }
  std::uint64_t misses() const { return misses_.load(std::memory_order_relaxed); }
  std::uint64_t acm_samplings() const { return acm_samplings_.load(std::memory_order_relaxed); }

 private:
  // What a world depends on (the fixtures alone are what the allowed-collision matrix depends on).
  struct Contents {
    model::Fixtures fixtures;
    std::vector<model::Object> objects;
    bool operator==(const Contents&) const = default;
  };

  // The kept world of `contents`, moved to the front as the most recently used; nullptr if none. Called
  // with mutex_ held.
  std::shared_ptr<const collision::CollisionWorld> TakeUpLocked(const Contents& contents);
  absl::StatusOr<std::shared_ptr<const collision::AllowedCollisionMatrix>> Acm(const model::Scene& scene,
                                                                               const Termination& termination);

  const robot::RobotModel& robot_;
  const WorldCacheOptions options_;
  std::mutex mutex_;
  std::list<std::pair<Contents, std::shared_ptr<const collision::CollisionWorld>>> worlds_;  // most recent first
  std::optional<model::Fixtures> acm_fixtures_;
  std::shared_ptr<const collision::AllowedCollisionMatrix> acm_;
  std::atomic<std::uint64_t> hits_{0};
  std::atomic<std::uint64_t> misses_{0};
  std::atomic<std::uint64_t> acm_samplings_{0};
};

}  // namespace tandem::server
