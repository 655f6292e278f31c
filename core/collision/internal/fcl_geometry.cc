#include "core/collision/internal/fcl_geometry.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <variant>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

namespace tandem::collision::internal {

std::shared_ptr<fcl::CollisionGeometryd> MakeGeometry(const model::Shape& shape) {
  return std::visit(
      [](const auto& s) -> std::shared_ptr<fcl::CollisionGeometryd> {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, model::Box>) {
          return std::make_shared<fcl::Boxd>(s.size.x, s.size.y, s.size.z);
        } else if constexpr (std::is_same_v<T, model::Cylinder>) {
          return std::make_shared<fcl::Cylinderd>(s.radius, s.length);
        } else if constexpr (std::is_same_v<T, model::Sphere>) {
          return std::make_shared<fcl::Sphered>(s.radius);
        } else {
          return nullptr;
        }
      },
      shape);
}

std::shared_ptr<fcl::CollisionGeometryd> MakeCapsule(double radius, double length) {
  return std::make_shared<fcl::Capsuled>(radius, length);
}

model::Shape Inflated(const model::Shape& shape, double by) {
  return std::visit(
      [by](const auto& s) -> model::Shape {
        using T = std::decay_t<decltype(s)>;
        const auto grown = [](double length, double d) { return std::max(0.0, length + d); };
        if constexpr (std::is_same_v<T, model::Box>) {
          return model::Box{{grown(s.size.x, 2 * by), grown(s.size.y, 2 * by), grown(s.size.z, 2 * by)}};
        } else if constexpr (std::is_same_v<T, model::Cylinder>) {
          return model::Cylinder{grown(s.radius, by), grown(s.length, 2 * by)};
        } else if constexpr (std::is_same_v<T, model::Sphere>) {
          return model::Sphere{grown(s.radius, by)};
        } else {
          return s;
        }
      },
      shape);
}

double BoundingRadius(const model::Shape& shape) {
  return std::visit(
      [](const auto& s) -> double {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, model::Box>) {
          return 0.5 * std::sqrt(s.size.x * s.size.x + s.size.y * s.size.y + s.size.z * s.size.z);
        } else if constexpr (std::is_same_v<T, model::Cylinder>) {
          return std::hypot(s.radius, s.length / 2);
        } else if constexpr (std::is_same_v<T, model::Sphere>) {
          return s.radius;
        } else {
          return 0.0;
        }
      },
      shape);
}

PosedObject::PosedObject(const std::shared_ptr<fcl::CollisionGeometryd>& geometry, const Eigen::Isometry3d& pose)
    : fcl::CollisionObjectd(geometry) {
  const fcl::CollisionGeometryd& g = *collisionGeometry();
  if (const auto* box = dynamic_cast<const fcl::Boxd*>(&g)) {
    half_box_ = box->side / 2.0;
  } else if (const auto* cylinder = dynamic_cast<const fcl::Cylinderd*>(&g)) {
    half_z_ = cylinder->lz / 2.0;
    radius_ = cylinder->radius;
    disc_ = true;
  } else if (const auto* capsule = dynamic_cast<const fcl::Capsuled*>(&g)) {
    half_z_ = capsule->lz / 2.0;
    radius_ = capsule->radius;
  } else if (const auto* sphere = dynamic_cast<const fcl::Sphered*>(&g)) {
    radius_ = sphere->radius;
  }
  SetPose(pose);
}

void PosedObject::SetPose(const Eigen::Isometry3d& pose) {
  setTransform(pose);
  const Eigen::Matrix3d abs_rotation = pose.linear().cwiseAbs();
  const Eigen::Vector3d axis = abs_rotation.col(2);
  Eigen::Vector3d extent = abs_rotation * half_box_ + half_z_ * axis;
  if (disc_) {
    // A disc of radius r normal to the unit axis a reaches r * sqrt(1 - a_i^2) along world axis i.
    extent += radius_ * (Eigen::Vector3d::Ones() - axis.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
  } else {
    extent.array() += radius_;
  }
  aabb.min_ = pose.translation() - extent;
  aabb.max_ = pose.translation() + extent;
}

bool Collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b, fcl::Contactd* contact) {
  fcl::CollisionRequestd request;
  request.enable_contact = contact != nullptr;
  fcl::CollisionResultd result;
  fcl::collide(&a, &b, request, result);
  if (!result.isCollision()) return false;
  if (contact != nullptr) *contact = result.getContact(0);
  return true;
}

double Distance(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b, Eigen::Vector3d& point_a,
                Eigen::Vector3d& point_b) {
  // Signed: for overlapping parts FCL then gives the penetration's witness points instead of none.
  fcl::DistanceRequestd request(/*enable_nearest_points=*/true, /*enable_signed_distance=*/true);
  fcl::DistanceResultd result;
  try {
    fcl::distance(&a, &b, request, result);
  } catch (const std::logic_error&) {
    // FCL's penetration search (libccd's EPA) throws on faces that lie flush, e.g. a cube standing on the
    // table: they touch. Their witness is the middle of the overlap of their bounding boxes.
    const fcl::AABBd& box_a = a.getAABB();
    const fcl::AABBd& box_b = b.getAABB();
    point_a = point_b = 0.5 * (box_a.min_.cwiseMax(box_b.min_) + box_a.max_.cwiseMin(box_b.max_));
    return 0.0;
  }
  point_a = result.nearest_points[0];
  point_b = result.nearest_points[1];
  return std::max(result.min_distance, 0.0);
}

std::vector<RobotPrimitive> RobotPrimitives(const robot::RobotModel& robot) {
  std::vector<RobotPrimitive> primitives;
  for (int link = 0; link < static_cast<int>(robot.links().size()); ++link) {
    const robot::Link& l = robot.links()[link];
    for (const robot::CollisionPrimitive& primitive : l.collisions) {
      primitives.push_back({l.body, link, primitive.shape, l.pose_in_body * primitive.pose});
    }
  }
  return primitives;
}

RobotObjects::RobotObjects(std::span<const RobotPrimitive> primitives, int num_bodies)
    : primitives_(primitives), body_poses_(num_bodies, Eigen::Isometry3d::Identity()) {
  objects_.reserve(primitives.size());
  for (const RobotPrimitive& primitive : primitives) objects_.emplace_back(MakeGeometry(primitive.shape));
}

void RobotObjects::Update(const robot::Kinematics& kinematics, const Eigen::Isometry3d& base,
                          std::span<const double> q) {
  kinematics.BodyPoses(q, body_poses_);
  for (Eigen::Isometry3d& pose : body_poses_) pose = base * pose;
  for (size_t i = 0; i < objects_.size(); ++i) {
    objects_[i].SetPose(body_poses_[primitives_[i].body] * primitives_[i].pose_in_body);
  }
}

void RobotObjects::PoseLike(const RobotObjects& posed, int i) {
  objects_[i].SetPose(posed.body_poses_[primitives_[i].body] * primitives_[i].pose_in_body);
}

}  // namespace tandem::collision::internal
