#pragma once
// Inputs and results of collision queries: the parts of the cell a contact or a distance names, the human's
// capsules and an object carried by the robot. Poses and points are in the cell frame, lengths in metres.

#include <limits>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

#include "absl/status/status.h"

#include "core/model/scene.h"

namespace tandem::collision {

// What kind of part of the cell an Entity is.
enum class EntityKind {
  kRobotLink,       // a link of the robot (by URDF link name)
  kAttachedObject,  // the object the robot carries (by object id)
  kObstacle,        // a static obstacle of the scene (by obstacle id)
  kObject,          // an object of the scene, e.g. a cube (by object id)
  kHuman,           // a capsule of the human (by capsule name)
};

// The stable lower-case name of a kind ("robot_link", "attached_object", "obstacle", "object", "human").
std::string_view ToString(EntityKind kind);

// A part of the cell, as named in contacts and distances.
struct Entity {
  EntityKind kind = EntityKind::kRobotLink;
  std::string name;
  bool operator==(const Entity&) const = default;
};

// Two overlapping parts. `robot` is the robot's side: one of its links or the object it carries.
struct Contact {
  Entity robot;
  Entity other;  // a robot link (self-collision), an obstacle, an object or a human capsule
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // a point of the overlap, as FCL reports it
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();    // unit, from `robot` towards `other`
  double penetration_depth = 0.0;
};

// The closest pair between the robot's side (links and carried object) and one group of other parts.
struct Clearance {
  // 0 when they touch or overlap; +infinity when the group is empty or nothing lies within the query's
  // max_distance (then the names and points are unset).
  double distance = std::numeric_limits<double>::infinity();
  Entity robot;
  Entity other;
  Eigen::Vector3d robot_point = Eigen::Vector3d::Zero();  // nearest point on `robot`
  Eigen::Vector3d other_point = Eigen::Vector3d::Zero();  // nearest point on `other`
};

// Distances of the robot to the static scene and to the human, kept apart because they serve different
// ends: clearance for planning, speed-and-separation monitoring for the human.
struct DistanceResult {
  Clearance environment;  // obstacles and objects, without the allowed ones
  Clearance human;        // the human's capsules
};

// One capsule of the human mannequin: a segment of `length` along the pose's z axis, centred on the pose,
// swept by a sphere of `radius` (FCL's Capsule: length is between the centres of the end spheres).
struct HumanCapsule {
  std::string name;  // e.g. "trunk", "left_forearm"; names it in contacts and distances
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  double radius = 0.0;
  double length = 0.0;
};

// The clearance a CollisionChecker keeps, and the motion bound that makes it hold along a whole segment.
// A state is valid when the robot, its links and the carried object grown by padding_m() on every side,
// touch nothing but the margin-exempt entities (CollisionChecker::SetMarginExempt). A MotionValidator then
// checks a segment at states close enough that no point of the robot or its load moves more than
// sweep_allowance_m from the nearest checked state (CollisionChecker::SweepBound): every configuration of
// the segment then keeps margin_m. Self-collisions are checked at the exact size.
struct SafetyMargin {
  double margin_m = 0.0;           // least distance kept, m; >= 0
  double sweep_allowance_m = 0.0;  // m; >= 0; 0: segments are checked at their fixed resolution only
  double padding_m() const { return margin_m + sweep_allowance_m; }
};

// The largest margin and allowance a checker takes, m: beyond a few centimetres the gripper no longer fits
// between the cubes of a mosaic, and padding that grows the arm by a decimetre is a different robot.
inline constexpr double kMaxSafetyMargin = 0.1;

// OK when both lengths are finite and within [0, kMaxSafetyMargin]; INVALID_ARGUMENT naming the field and
// the value otherwise.
absl::Status ValidateSafetyMargin(const SafetyMargin& margin);

// How much smaller a carried object counts against what it may touch (the margin-exempt entities and the
// robot's own bodies), m: the cube resting on the table at the pick and the place is then in contact, not
// in collision (FCL counts touching, and IK's rounding puts it a hair below the surface).
inline constexpr double kCarriedContactTolerance = 0.001;

// An object the robot carries, rigidly attached to one of its links (the tcp for a grasped cube). It moves
// with that link, is checked against the scene, the human and every robot body except the one it hangs
// from (the gripper holds it), and the scene's own copy of the object (same id) is no longer checked.
struct AttachedObject {
  std::string id;
  model::Shape shape;
  std::string link;  // the link it is attached to; empty: the robot's tip link (tcp)
  // Pose of the object's centre in the link's frame: the grasp transform.
  Eigen::Isometry3d pose_in_link = Eigen::Isometry3d::Identity();
};

}  // namespace tandem::collision
