#include "core/collision/allowed_collision_sampling.h"

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/collision/internal/fcl_geometry.h"
#include "core/common/str_cat.h"
#include "core/model/eigen_pose.h"
#include "core/model/scene_validation.h"
#include "core/robot/kinematics.h"

namespace tandem::collision {
namespace {

using internal::PosedObject;

// A random joint vector, uniform within the limits; continuous joints in [-pi, pi].
class ConfigurationSampler {
 public:
  ConfigurationSampler(const std::vector<robot::Joint>& joints, std::uint64_t seed) : rng_(seed) {
    for (const robot::Joint& joint : joints) {
      const bool continuous = joint.type == robot::JointType::kContinuous;
      ranges_.emplace_back(continuous ? -std::numbers::pi : joint.limits.lower,
                           continuous ? std::numbers::pi : joint.limits.upper);
    }
  }

  void Sample(std::vector<double>& q) {
    for (size_t i = 0; i < ranges_.size(); ++i) q[i] = ranges_[i](rng_);
  }

 private:
  std::mt19937_64 rng_;
  std::vector<std::uniform_real_distribution<double>> ranges_;
};

// True when any primitive of `a` overlaps any primitive of `b`; the objects are indexed like primitives.
bool BodiesCollide(const std::vector<int>& a, const std::vector<int>& b, internal::RobotObjects& objects) {
  for (int i : a) {
    for (int j : b) {
      if (objects[i].getAABB().overlap(objects[j].getAABB()) && internal::Collide(objects[i], objects[j])) return true;
    }
  }
  return false;
}

bool BodyCollidesWith(const std::vector<int>& body, const PosedObject& fixture, internal::RobotObjects& objects) {
  for (int i : body) {
    if (objects[i].getAABB().overlap(fixture.getAABB()) && internal::Collide(objects[i], fixture)) return true;
  }
  return false;
}

// The bodies the track alone carries: the root and every body below it reached through prismatic joints
// only. They keep their orientation and height in the cell and slide along the rail, so their contact with
// the fixture they ride in holds by construction; the first revolute joint ends them.
int TrackCarriedBodies(const std::vector<robot::Joint>& joints) {
  int bodies = 1;
  while (bodies <= static_cast<int>(joints.size()) && joints[bodies - 1].type == robot::JointType::kPrismatic) {
    ++bodies;
  }
  return bodies;
}

}  // namespace

absl::StatusOr<AllowedCollisionMatrix> ComputeAllowedCollisionMatrix(const robot::RobotModel& robot,
                                                                     const model::Scene& cell,
                                                                     const AcmSamplingOptions& options,
                                                                     const Termination& termination) {
  if (options.num_samples < 1) {
    return absl::InvalidArgumentError(StrCat("num_samples: ", options.num_samples, " must be >= 1"));
  }
  if (auto s = model::ValidatePose(cell.robot_base, "robot_base"); !s.ok()) return s;
  std::vector<PosedObject> fixtures;
  for (size_t i = 0; i < cell.obstacles.size(); ++i) {
    const model::Obstacle& obstacle = cell.obstacles[i];
    if (auto s = model::ValidateObstacle(obstacle, StrCat("obstacles[", i, "]")); !s.ok()) return s;
    fixtures.emplace_back(internal::MakeGeometry(obstacle.shape), model::ToIsometry(obstacle.pose));
  }

  const std::vector<internal::RobotPrimitive> primitives = internal::RobotPrimitives(robot);
  const int bodies = robot.num_bodies();
  std::vector<std::vector<int>> body_primitives(bodies);
  for (size_t i = 0; i < primitives.size(); ++i) body_primitives[primitives[i].body].push_back(static_cast<int>(i));
  const auto name = [&](int body) -> const std::string& { return robot.links()[robot.body_link(body)].name; };

  // Contact counts: body pairs (a < b, not adjacent) and (body, fixture) pairs.
  std::vector<int> pair_hits(static_cast<std::size_t>(bodies) * static_cast<std::size_t>(bodies), 0);
  std::vector<int> fixture_hits(bodies * fixtures.size(), 0);
  const robot::Kinematics kinematics(robot);
  const Eigen::Isometry3d base = model::ToIsometry(cell.robot_base);
  internal::RobotObjects objects(primitives, bodies);
  ConfigurationSampler sampler(robot.joints(), options.seed);
  std::vector<double> q(robot.num_joints());
  for (int sample = 0; sample < options.num_samples; ++sample) {
    if (sample % 64 == 0) {
      if (termination.Cancelled()) return absl::CancelledError("cancelled while sampling the allowed-collision matrix");
      if (termination.Expired()) {
        return absl::DeadlineExceededError(StrCat("the deadline came while sampling the allowed-collision matrix (",
                                                  sample, " of ", options.num_samples, " samples)"));
      }
    }
    sampler.Sample(q);
    objects.Update(kinematics, base, q);
    for (int a = 0; a < bodies; ++a) {
      for (int b = a + 2; b < bodies; ++b) {
        if (BodiesCollide(body_primitives[a], body_primitives[b], objects)) ++pair_hits[a * bodies + b];
      }
      for (size_t f = 0; f < fixtures.size(); ++f) {
        if (BodyCollidesWith(body_primitives[a], fixtures[f], objects)) ++fixture_hits[a * fixtures.size() + f];
      }
    }
  }

  // The track is recognised by the id the options give, not by its overlap: a table grown around the
  // robot or moved onto the rail overlaps the carriage in every sample just as the rail does, and allowing
  // that would hide the carriage's collision with it. Only the track-carried bodies get the allowance, so a
  // track grown around the arm is still a collision of the arm.
  const int track_carried = TrackCarriedBodies(robot.joints());
  const auto rides_in = [&](int body, size_t fixture) {
    return body < track_carried && cell.obstacles[fixture].id == options.track_fixture;
  };
  AllowedCollisionMatrix acm;
  for (int a = 0; a < bodies; ++a) {
    if (body_primitives[a].empty()) continue;
    for (int b = a + 1; b < bodies; ++b) {
      if (body_primitives[b].empty()) continue;
      const int hits = pair_hits[a * bodies + b];
      if (b == a + 1) {
        acm.Allow(name(a), name(b), AllowedReason::kAdjacent);
      } else if (hits == 0 || hits == options.num_samples) {
        acm.Allow(name(a), name(b), hits == 0 ? AllowedReason::kNever : AllowedReason::kAlways);
      }
    }
    for (size_t f = 0; f < fixtures.size(); ++f) {
      const int hits = fixture_hits[a * fixtures.size() + f];
      if (hits == 0) {
        acm.Allow(name(a), cell.obstacles[f].id, AllowedReason::kNever);
      } else if (hits == options.num_samples && rides_in(a, f)) {
        acm.Allow(name(a), cell.obstacles[f].id, AllowedReason::kAlways);
      }
    }
  }
  return acm;
}

}  // namespace tandem::collision
