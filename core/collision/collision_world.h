#pragma once
// The collision world: the robot's collision geometry, its allowed-collision matrix and the cell's static
// scene (obstacles such as the table and the track, objects such as the cubes) in an FCL broad-phase
// structure. Slots are not solid and are left out.
//
// Thread safety: a CollisionWorld is immutable once built and is shared read-only, through
// shared_ptr<const CollisionWorld>, by any number of threads. Everything that changes per query (the
// robot's posed FCL objects, the carried object, the human's capsules, the allowed objects) lives in a
// CollisionChecker, one per thread, because FCL objects carry their transforms as mutable state. When the
// static scene changes, build a new world (for one object moved, as a cube placed, derive it with
// WithObjectAt); checkers keep the world they were made with.

#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "core/collision/allowed_collision_matrix.h"
#include "core/model/scene.h"
#include "core/robot/kinematics.h"
#include "core/robot/robot_model.h"

namespace tandem::collision {

namespace internal {
struct WorldData;
}  // namespace internal

// OK when every obstacle and object id differs from the others and from the robot's link names: contacts,
// distances, the ACM and allow-lists name entities by id alone. INVALID_ARGUMENT naming the field otherwise.
// The server checks it before a scene or an object is stored, so that every stored scene makes a world.
absl::Status CheckEntityIds(const robot::RobotModel& robot, const model::Scene& scene);

// What a scene must be to be stored for `robot` (ImportScene, and the fuzzers that play it): valid on its
// own (model::ValidateScene, whose messages name the file's fields), with ids that make a world
// (CheckEntityIds), and a robot configuration, when it gives one, that the robot can have.
absl::Status ValidateStorableScene(const robot::RobotModel& robot, const model::Scene& scene);

class CollisionWorld {
 public:
  // Builds the world of `robot` placed at scene.robot_base, with the scene's obstacles and objects (objects
  // are boxes of their size). `acm` names robot bodies and scene ids; a name that is neither is ignored, so
  // that one matrix serves every scene of a cell. Adjacent bodies are never checked, whatever `acm` says.
  // Errors: INVALID_ARGUMENT naming the field for an invalid obstacle, object or robot_base pose (see
  // model::ValidateObstacle), or an id used twice among obstacles, objects and robot links.
  static absl::StatusOr<std::shared_ptr<const CollisionWorld>> Create(const robot::RobotModel& robot,
                                                                      const model::Scene& scene,
                                                                      const AllowedCollisionMatrix& acm);
  // This world with the object `object_id` at `pose` instead, as when the robot releases a cube in its
  // slot: the robot's geometry and the ACM's resolution are this world's, only the broad phase is built
  // again. Equal to Create on the scene with that object moved. Errors: NOT_FOUND when no object of the
  // world has that id (an obstacle's id included); INVALID_ARGUMENT naming `pose` for an invalid pose.
  absl::StatusOr<std::shared_ptr<const CollisionWorld>> WithObjectAt(const std::string& object_id,
                                                                    const model::Pose& pose) const;
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  const robot::RobotModel& robot() const;
  const robot::Kinematics& kinematics() const;
  const AllowedCollisionMatrix& acm() const;
  // Pose of the robot's root (the track origin) in the cell frame.
  const Eigen::Isometry3d& robot_base() const;
  // Number of primitive pairs a self-collision check tests (before their AABBs are compared).
  int num_self_collision_pairs() const;

 private:
  friend class CollisionChecker;
  explicit CollisionWorld(std::unique_ptr<internal::WorldData> data);

  std::unique_ptr<const internal::WorldData> data_;
};

}  // namespace tandem::collision
