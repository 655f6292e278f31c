#pragma once
// The cell for collision tests: the repository's UR5-on-a-track URDF and its scenes (read by
// tests/common/shipped_scenes.h), a small cell built in code, and a sampled ACM shared by the tests of one
// binary.

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "core/collision/allowed_collision_matrix.h"
#include "core/collision/allowed_collision_sampling.h"
#include "core/model/scene.h"
#include "core/robot/kinematics.h"
#include "core/robot/robot_model.h"
#include "tests/common/scene_fixtures.h"
#include "tests/common/shipped_scenes.h"

namespace tandem::collision::testing {

// Home, as in data/README.md.
inline const std::vector<double> kHome = {0, 0, -1.5708, 1.5708, -1.5708, -1.5708, 0};

using tandem::testing::ShippedScene;
using tandem::testing::SourcePath;

// The cell's robot, read once per test binary.
inline const robot::RobotModel& Robot() {
  static const robot::RobotModel* robot = [] {
    auto model = robot::RobotModel::FromUrdfFile(SourcePath("data/robot/ur5_track.urdf"));
    if (!model.ok()) throw std::runtime_error(std::string(model.status().message()));
    return new robot::RobotModel(*std::move(model));
  }();
  return *robot;
}

// The cell of data/cell/cell.json: robot base at the track origin, the table and the track.
inline model::Scene Cell() {
  model::Scene scene;
  scene.name = "cell";
  scene.robot_base.position = {0, 0, 0.75};
  scene.obstacles.push_back({"table", model::Box{{1.8, 0.8, 0.75}}, {{0, 0.55, 0.375}, {}}});
  scene.obstacles.push_back({"track", model::Box{{1.8, 0.24, 0.75}}, {{0, 0, 0.375}, {}}});
  return scene;
}

// A free 5 cm blue cube centred at `centre`.
inline model::Object Cube(const std::string& id, const model::Vector3& centre) {
  model::Object cube = tandem::testing::Cube(id, "blue", centre.x, centre.y);
  cube.pose.position = centre;
  return cube;
}

// The ACM of the robot in Cell(), sampled once per test binary. 2000 samples keep the tests fast; for this
// URDF they give the same matrix as 5000 or 20000.
inline const AllowedCollisionMatrix& SampledAcm() {
  static const AllowedCollisionMatrix* acm = [] {
    auto computed = ComputeAllowedCollisionMatrix(Robot(), Cell(), {.num_samples = 2000, .seed = 7});
    if (!computed.ok()) throw std::runtime_error(std::string(computed.status().message()));
    return new AllowedCollisionMatrix(*std::move(computed));
  }();
  return *acm;
}

// A joint vector that puts the tcp at `position` (cell frame, robot base at the track origin of Cell())
// pointing straight down, found by damped least squares from a posture above the table with the track at
// 0. Throws when it does not converge, so that a test never runs on a wrong posture.
inline std::vector<double> TcpDownAt(const Eigen::Vector3d& position) {
  const robot::Kinematics kinematics(Robot());
  std::vector<double> q = {0, -1.5708, -1.5708, 1.5708, -1.5708, -1.5708, 0};
  const Eigen::Matrix3d down = kinematics.TipPose(q).linear();
  const Eigen::Vector3d target = position - Eigen::Vector3d(0, 0, 0.75);
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(6, kinematics.num_joints());
  for (int iteration = 0; iteration < 200; ++iteration) {
    const Eigen::Isometry3d tip = kinematics.TipPose(q);
    Eigen::Matrix<double, 6, 1> error;
    const Eigen::AngleAxisd rotation_error(down * tip.linear().transpose());
    error << target - tip.translation(), rotation_error.angle() * rotation_error.axis();
    if (error.norm() < 1e-10) return q;
    kinematics.TipJacobian(q, jacobian);
    const Eigen::Matrix<double, 6, 6> jjt =
        jacobian * jacobian.transpose() + 1e-6 * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::VectorXd step = jacobian.transpose() * jjt.ldlt().solve(error);
    for (int i = 0; i < kinematics.num_joints(); ++i) q[i] += step[i];
  }
  throw std::runtime_error("TcpDownAt did not converge");
}

}  // namespace tandem::collision::testing
