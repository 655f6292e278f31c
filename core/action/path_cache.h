#pragma once
// The memory of the pre-computed baseline (the paper's offline method, after Pellegrinelli et al.): one
// configuration per key point of the cell as it was set up (the approach, grasp and retreat at each cube;
// the approach, place and retreat at each slot), and the paths between them that a mosaic can need, planned
// once in an explicit offline phase (offline_paths.h) on the world the cache was made for. Online the
// baseline goes to the nearest key point and replays the stored path, blind to what changed since: cubes
// taken from the supply or placed in the mosaic, and the human, who is never in it. The action planner
// re-checks a replayed path against the current world and plans the movement online when it now collides
// (a fallback) or when no path was stored for it (a miss), as a competent user of an offline roadmap would
// rather than drive into something. Nothing planned online is stored: the store is the offline phase's.
//
// Bounded: past `max_paths` stored paths the least recently used one goes (a long-running server would
// otherwise keep every path of every cell it ever ran).
//
// Thread safety: all members may be called concurrently. The offline phase takes offline_mutex() so that
// only one runs on a cache at a time.

#include <compare>
#include <cstddef>
#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "core/action/action_model.h"
#include "core/collision/collision_types.h"
#include "core/collision/collision_world.h"
#include "core/motion/multi_goal_planner.h"

namespace tandem::action {

// A movement as the cache knows it: where from and to, what the gripper holds, which objects the fingers
// may touch and what the margin does not hold against, and the clearance it keeps. A stored path is found
// by its ends and what the gripper holds (from, to, carried size and grasp): the lists depend on where the
// other cubes are, which the baseline is blind to.
struct PathQuery {
  std::vector<double> from;
  std::vector<double> to;
  std::optional<collision::AttachedObject> carried;
  int carried_grasp = -1;  // with `carried`: the grasp holding it, which fixes its pose in the tool
  std::vector<std::string> allowed_objects;
  collision::SafetyMargin safety;          // the clearance the path keeps
  std::vector<std::string> margin_exempt;  // entities the safety margin does not hold against
};

// A point of the cell the offline phase gives one configuration: the end of a movement at a cube (pick
// side: object_id set, grasp -1; its KeyConfiguration says which grasp) or at a slot for the grasp the
// cube is held by (place side: slot_label and grasp set).
struct KeyPoint {
  TargetKind target = TargetKind::kPrePick;
  std::string object_id;
  std::string slot_label;
  int grasp = -1;
  auto operator<=>(const KeyPoint&) const = default;
};

// A key point's configuration and, at a cube, the grasp it holds the cube by.
struct KeyConfiguration {
  std::vector<double> q;
  int grasp = 0;
};

// The stored paths a cache keeps at most unless told otherwise (a few cells' offline phases).
inline constexpr std::size_t kDefaultMaxCachedPaths = 20000;

struct PathCacheStatistics {
  int64_t hits = 0;       // online lookups that found a stored path
  int64_t misses = 0;     // online lookups that found none: planned online
  int64_t fallbacks = 0;  // stored paths that collided in the current world: planned online
  int64_t paths = 0;      // stored now
  int64_t evictions = 0;  // dropped for the bound
  // The offline phases run on the cache (offline_paths.h): paths they planned, those the planner found no
  // path for within the budget, and their time.
  int64_t offline_paths = 0;
  int64_t offline_failures = 0;
  double offline_planning_time_s = 0.0;
};

class PathCache {
 public:
  explicit PathCache(std::shared_ptr<const collision::CollisionWorld> world,
                     std::size_t max_paths = kDefaultMaxCachedPaths);

  // The world every stored path was planned on: the cell as set up.
  const std::shared_ptr<const collision::CollisionWorld>& world() const { return world_; }

  // The stored path of `query`, counted as a hit, or nullopt, counted as a miss.
  std::optional<motion::MovementResult> Find(const PathQuery& query);
  // Whether a path is stored for `query`, counting nothing (the offline phase skips what it stored).
  bool Contains(const PathQuery& query) const;
  // Stores `path` (a kExactSolution) for `query`, replacing any other.
  void Store(const PathQuery& query, motion::MovementResult path);
  void CountFallback();
  // What an offline phase planned: `paths` paths, `failures` of them without a solution, in `time_s`.
  void CountOfflinePhase(int64_t paths, int64_t failures, double time_s);

  // The key configuration of `point`, or nullopt when the offline phase gave it none.
  std::optional<KeyConfiguration> Key(const KeyPoint& point) const;
  void SetKey(const KeyPoint& point, KeyConfiguration key);
  // Whether an offline phase ran to its end on this cache.
  bool complete() const;
  void MarkComplete();
  std::mutex& offline_mutex() { return offline_mutex_; }

  PathCacheStatistics statistics() const;

 private:
  using PathKey = std::tuple<std::vector<double>, std::vector<double>, double, double, double, int>;
  static PathKey KeyOf(const PathQuery& query);

  std::shared_ptr<const collision::CollisionWorld> world_;
  const std::size_t max_paths_;
  mutable std::mutex mutex_;
  std::mutex offline_mutex_;
  std::list<PathKey> recency_;  // most recently used first
  std::map<PathKey, std::pair<motion::MovementResult, std::list<PathKey>::iterator>> paths_;
  std::map<KeyPoint, KeyConfiguration> keys_;
  bool complete_ = false;
  PathCacheStatistics statistics_;
};

}  // namespace tandem::action
