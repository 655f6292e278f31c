#pragma once
// The memory of the pre-computed baseline (the paper's offline method): a path between two configurations
// is planned once, on the collision world the cache was made for, and replayed from then on. It is blind to
// whatever changed since: cubes taken from the supply or placed in the mosaic, and the human, who is never
// in it. The action planner re-checks a replayed path against the current world and plans the movement
// online when it now collides, as a competent user of an offline roadmap would rather than drive into it.
//
// "Paths between all points" are computed on first use: the key points (goal configurations) of a scene
// run into the hundreds of thousands of pairs, of which a process uses a few hundred. A path computed on
// first use is the one an all-pairs precomputation would have stored, since both plan on the same world.
//
// Bounded: past `max_paths` stored paths the least recently used one goes (a long-running server would
// otherwise keep every path of every mosaic it ever ran).
//
// Thread safety: all members may be called concurrently; two callers missing the same key both plan it
// and the first to finish is kept.

#include <cstddef>
#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include "absl/status/statusor.h"
#include "core/collision/collision_types.h"
#include "core/collision/collision_world.h"
#include "core/motion/multi_goal_planner.h"

namespace tandem::action {

// A movement as the cache knows it: where from and to, what the gripper holds and which objects the
// fingers may touch.
struct PathQuery {
  std::vector<double> from;
  std::vector<double> to;
  std::optional<collision::AttachedObject> carried;
  int carried_grasp = -1;  // with `carried`: the grasp holding it, which fixes its pose in the tool
  std::vector<std::string> allowed_objects;
};

struct CachedPath {
  motion::MovementResult result;  // as PlanToGoalSet returned it when it was planned
  bool hit = false;               // true: replayed from the cache; false: planned by this call
};

// The stored paths a cache keeps at most unless told otherwise (a few thousand pick-and-places' worth).
inline constexpr std::size_t kDefaultMaxCachedPaths = 20000;

struct PathCacheStatistics {
  int64_t hits = 0;
  int64_t misses = 0;
  int64_t paths = 0;                     // stored now
  int64_t evictions = 0;                 // dropped for the bound
  double offline_planning_time_s = 0.0;  // spent planning the misses, stored or not
};

class PathCache {
 public:
  explicit PathCache(std::shared_ptr<const collision::CollisionWorld> world,
                     std::size_t max_paths = kDefaultMaxCachedPaths);

  // The world every stored path was planned on.
  const std::shared_ptr<const collision::CollisionWorld>& world() const { return world_; }

  // The stored path of `query`, or one planned now on world() with `options` (a single goal, no human),
  // stored when the planner found it. Errors as PlanToGoalSet's and the checker's.
  absl::StatusOr<CachedPath> Path(const PathQuery& query, const motion::MovementPlanningOptions& options,
                                  const Termination& termination);

  PathCacheStatistics statistics() const;

 private:
  using Key = std::tuple<std::vector<double>, std::vector<double>, std::string, int, std::vector<std::string>>;
  static Key KeyOf(const PathQuery& query);

  std::shared_ptr<const collision::CollisionWorld> world_;
  const std::size_t max_paths_;
  mutable std::mutex mutex_;
  std::list<Key> recency_;  // most recently used first
  std::map<Key, std::pair<motion::MovementResult, std::list<Key>::iterator>> paths_;
  PathCacheStatistics statistics_;
};

}  // namespace tandem::action
