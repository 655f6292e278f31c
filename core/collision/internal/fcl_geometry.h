#pragma once
// FCL plumbing shared by the collision module's classes: shape conversion, tightly bounded collision
// objects and the robot's primitives. Not for other modules: FCL types stay out of the public headers.

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <fcl/geometry/collision_geometry.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/contact.h>
#include <Eigen/Geometry>

#include "core/model/scene.h"
#include "core/robot/kinematics.h"
#include "core/robot/robot_model.h"

namespace tandem::collision::internal {

// FCL geometry of a box, cylinder or sphere centred on its frame (FCL's convention, as in model::Shape);
// nullptr for monostate.
std::shared_ptr<fcl::CollisionGeometryd> MakeGeometry(const model::Shape& shape);
// FCL geometry of a capsule along z: `length` between the centres of its end spheres.
std::shared_ptr<fcl::CollisionGeometryd> MakeCapsule(double radius, double length);

// `shape` grown by `by` (>= 0, or < 0 to shrink) on every side: a box by 2 by along each axis, a cylinder by
// `by` in radius and 2 by in length, a sphere by `by` in radius. Grown, it holds every point within `by` of
// the shape (for a box or cylinder a little more, at the edges); a size shrunk below zero stays zero.
model::Shape Inflated(const model::Shape& shape, double by);
// Radius of the smallest sphere about the shape's centre that holds it; 0 for monostate.
double BoundingRadius(const model::Shape& shape);

// A collision object that keeps a tight world AABB for its pose. FCL's own computeAABB bounds the shape's
// bounding sphere, two to three times too wide for the arm's long cylinders, and every false overlap costs
// a narrow-phase test. Only the shapes MakeGeometry and MakeCapsule build are supported.
class PosedObject : public fcl::CollisionObjectd {
 public:
  explicit PosedObject(const std::shared_ptr<fcl::CollisionGeometryd>& geometry,
                       const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity());
  // Moves the object and recomputes its AABB.
  void SetPose(const Eigen::Isometry3d& pose);

 private:
  // The shape as a segment of half length `half_z` along local z, swept by a box of `half_box` (boxes), a
  // sphere (spheres, capsules) or a disc (cylinders) of `radius`.
  Eigen::Vector3d half_box_ = Eigen::Vector3d::Zero();
  double half_z_ = 0.0;
  double radius_ = 0.0;
  bool disc_ = false;
};

// True when the two objects overlap; `contact` (optional) receives FCL's contact point, normal (from a to b)
// and penetration depth. The caller has tested their AABBs.
bool Collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b, fcl::Contactd* contact = nullptr);

// Distance between two objects with their nearest points (world frame); 0 when they touch or overlap, the
// points then being the witnesses of the penetration.
double Distance(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b, Eigen::Vector3d& point_a,
                Eigen::Vector3d& point_b);

// One collision primitive of the robot, with its pose folded into its body's frame.
struct RobotPrimitive {
  int body = 0;
  int link = 0;  // index into RobotModel::links()
  model::Shape shape;
  Eigen::Isometry3d pose_in_body = Eigen::Isometry3d::Identity();
};

// Every primitive of the robot's links, grouped by body in chain order.
std::vector<RobotPrimitive> RobotPrimitives(const robot::RobotModel& robot);

// The robot's primitives as FCL objects, posed for a joint vector. One instance per thread: posing mutates.
class RobotObjects {
 public:
  RobotObjects(std::span<const RobotPrimitive> primitives, int num_bodies);

  // Poses every primitive for q, the robot's root placed at `base` in the cell frame.
  void Update(const robot::Kinematics& kinematics, const Eigen::Isometry3d& base, std::span<const double> q);

  int size() const { return static_cast<int>(objects_.size()); }
  PosedObject& operator[](int i) { return objects_[i]; }
  const PosedObject& operator[](int i) const { return objects_[i]; }
  // Poses primitive i as `posed` (a copy of the same robot, e.g. its exact one) poses its body.
  void PoseLike(const RobotObjects& posed, int i);

  // Pose of `body` in the cell frame after the last Update.
  const Eigen::Isometry3d& body_pose(int body) const { return body_poses_[body]; }

 private:
  std::span<const RobotPrimitive> primitives_;
  std::vector<PosedObject> objects_;
  std::vector<Eigen::Isometry3d> body_poses_;
};

}  // namespace tandem::collision::internal
