#pragma once
// Collision and distance queries of the robot at a joint configuration against itself, the static scene of
// a CollisionWorld, the human's capsules and an object the robot carries.
//
// Thread safety: a CollisionChecker is NOT thread-safe; give each planning thread its own. It is cheap to
// make (about a dozen FCL shapes) and holds everything a query mutates: the robot's FCL objects and their
// transforms, the carried object, the human's capsules and the allowed objects. The world it reads is
// immutable and shared (see collision_world.h).
//
// What is checked: robot body pairs the world's ACM does not allow (never adjacent ones); every robot
// body against every obstacle and object except the pairs the ACM allows and the allowed objects; the
// robot against the human's capsules; the carried object against the scene, the human and every robot
// body but the one it hangs from. Against the scene and the human the robot and the carried object count
// grown by the SafetyMargin's padding, except against the margin-exempt entities; self-collisions and the
// carried object against the robot count at the exact size (the carried object kCarriedContactTolerance
// smaller, as against the margin-exempt entities). Distances are exact: they measure the margin. Joint vectors are in the order of RobotModel::joints() and are not
// checked for size or limits here (hot path): callers from outside the core use robot::CheckJointPositions.

#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/collision/collision_types.h"
#include "core/collision/collision_world.h"

namespace tandem::collision {

class CollisionChecker {
 public:
  // `margin` (see SafetyMargin): callers take it from ValidateSafetyMargin; a value out of range is clamped
  // into [0, kMaxSafetyMargin].
  explicit CollisionChecker(std::shared_ptr<const CollisionWorld> world, const SafetyMargin& margin = {});
  ~CollisionChecker();
  CollisionChecker(CollisionChecker&&) noexcept;
  CollisionChecker& operator=(CollisionChecker&&) noexcept;

  const CollisionWorld& world() const { return *world_; }
  const SafetyMargin& safety_margin() const;

  // Objects (by id) that are not checked at all until the next call: the cube about to be grasped, which
  // the fingers touch. Replaces the previous list. NOT_FOUND naming the id for an id that is no object of
  // the scene (the list is then left unchanged).
  absl::Status SetAllowedObjects(std::span<const std::string> ids);

  // Obstacles and objects (by id) the margin does not apply to until the next call: they are checked at
  // their exact size against the robot's exact links and the carried object's contact size, as what the
  // gripper must come close to at a grasp or a place (the table, the neighbouring cubes). Replaces the
  // previous list. NOT_FOUND naming the id for an id that is no obstacle or object of the scene (the list is
  // then left unchanged).
  absl::Status SetMarginExempt(std::span<const std::string> ids);

  // Replaces the human's capsules (poses in the cell frame), e.g. with every new human pose; an empty list
  // removes the human. INVALID_ARGUMENT naming the capsule for a non-finite pose, a radius <= 0 or a
  // length < 0 (the capsules are then left unchanged).
  absl::Status SetHumanCapsules(std::span<const HumanCapsule> capsules);

  // Attaches a carried object, replacing any other. INVALID_ARGUMENT for a shape without geometry;
  // NOT_FOUND for an unknown link. The scene's object with the same id, if any, is no longer checked.
  absl::Status Attach(const AttachedObject& object);
  // Drops the carried object; the scene's copy, if any, is checked again.
  void Detach();
  bool has_attached_object() const;

  // An upper bound on how far any point of the robot or of the carried object moves along the straight
  // joint-space segment q0 -> q1, m: sum over joints of |q1 - q0| times the joint's reach (1 for a
  // prismatic joint; for a revolute one the farthest any geometry beyond it can be from its axis, by the
  // triangle inequality over the chain's fixed offsets). MotionValidator steps by it.
  double SweepBound(std::span<const double> q0, std::span<const double> q1) const;

  // True when nothing checked overlaps at q. Stops at the first contact.
  bool IsValid(std::span<const double> q);
  // The first contact found at q (in no documented order), or nullopt when q is valid.
  std::optional<Contact> FirstContact(std::span<const double> q);
  // Every overlapping pair of named parts at q, for debugging (the CheckCollision RPC), one contact per pair
  // (the deepest over the links' primitives): self-collisions, then the static scene, then the human, then
  // the carried object's contacts.
  std::vector<Contact> Contacts(std::span<const double> q);

  // The smallest distances at q from the robot's links and carried object to the static scene and,
  // separately, to the human, with the closest pairs (0 when touching or overlapping). Pairs farther apart
  // than `max_distance` are skipped, which prunes the search: pass the largest distance that matters (e.g.
  // the speed-and-separation range); a group with none within it reports +infinity. Allowed objects and
  // ACM pairs are left out as in collision checks; self-distances are not computed.
  DistanceResult Distance(std::span<const double> q, double max_distance = std::numeric_limits<double>::infinity());

 private:
  struct State;

  std::shared_ptr<const CollisionWorld> world_;
  std::unique_ptr<State> state_;
};

}  // namespace tandem::collision
