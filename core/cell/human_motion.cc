#include "core/cell/human_motion.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/model/eigen_pose.h"

namespace tandem::cell {
namespace {

// Eases in and out, as a hand starts and stops: 0 -> 0, 1 -> 1, zero speed at both ends.
double Smooth(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

Eigen::Vector3d Lerp(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double s) { return a + s * (b - a); }

model::HumanState Translated(const model::HumanState& home, const Eigen::Vector3d& position) {
  model::HumanState moved = home;
  moved.pose.position = {position.x(), position.y(), position.z()};
  return moved;
}

Eigen::Vector3d ToEigen(const model::Vector3& v) { return {v.x, v.y, v.z}; }

Eigen::Vector3d Position(const model::HumanState& human) {
  return {human.pose.position.x, human.pose.position.y, human.pose.position.z};
}

}  // namespace

const model::Object* CubeTheHumanTakes(const std::vector<const model::Object*>& candidates,
                                       const model::HumanState& human) {
  const model::Object* nearest = nullptr;
  for (const model::Object* cube : candidates) {
    if (!nearest || (ToEigen(cube->pose.position) - Position(human)).norm() <
                        (ToEigen(nearest->pose.position) - Position(human)).norm()) {
      nearest = cube;
    }
  }
  return nearest;
}

HumanSnapshot IdleHuman(const model::HumanState& home, const HumanMotionOptions& options) {
  return {home, action::HumanPosture(home, std::nullopt, options.body)};
}

HumanTaskMotion::HumanTaskMotion(const model::HumanState& home, const Eigen::Vector3d& cube,
                                 const Eigen::Vector3d& slot, double duration_s, const HumanMotionOptions& options)
    : home_(home), cube_(cube), slot_(slot), duration_s_(std::max(duration_s, 1e-3)), options_(options) {}

model::HumanState HumanTaskMotion::StandingBefore(const Eigen::Vector3d& point) const {
  const Eigen::Isometry3d pose = model::ToIsometry(home_.pose);
  const Eigen::Vector3d left = pose.linear() * Eigen::Vector3d::UnitY();
  const Eigen::Vector3d forward = pose.linear() * Eigen::Vector3d::UnitX();
  const double step = std::clamp(left.dot(point - pose.translation()), -options_.max_step_m, options_.max_step_m);
  return Translated(home_, pose.translation() + step * left + options_.forward_step_m * forward);
}

Eigen::Vector3d HumanTaskMotion::RestingHand(const model::HumanState& base, action::Arm arm) const {
  const action::HumanBody& body = options_.body;
  const double side = arm == action::Arm::kLeft ? 1.0 : -1.0;
  const double arm_length = body.upper_arm_length + body.forearm_length + body.hand_length;
  const Eigen::Vector3d in_human_frame(0.0, side * body.shoulder_half_width,
                                       body.hip_height + body.torso_length - arm_length);
  return model::ToIsometry(base.pose) * in_human_frame;
}

HumanSnapshot HumanTaskMotion::At(double elapsed_s) const {
  const HumanReach reach = ReachAt(elapsed_s);
  return {reach.base, action::HumanPosture(reach.base, reach.target, options_.body)};
}

HumanSnapshot HumanTaskMotion::AtClearOf(double elapsed_s, collision::CollisionChecker& checker,
                                         std::span<const double> q) const {
  const HumanReach reach = ReachAt(elapsed_s);
  return {reach.base, action::HumanPostureClearOf(reach.base, reach.target, checker, q, options_.body)};
}

HumanReach HumanTaskMotion::ReachAt(double elapsed_s) const {
  const HumanTaskPhases& p = options_.phases;
  const double f = std::clamp(elapsed_s / duration_s_, 0.0, 1.0);
  const model::HumanState at_cube = StandingBefore(cube_);
  const model::HumanState at_slot = StandingBefore(slot_);
  const action::Arm arm = action::ReachFor(at_cube, cube_).arm;
  const double grasp_at = p.reach, carry_at = p.reach + p.grasp, release_at = carry_at + p.carry,
               return_at = release_at + p.release;
  Eigen::Vector3d base, hand;
  if (f < grasp_at) {
    const double s = Smooth(f / p.reach);
    base = Lerp(Position(home_), Position(at_cube), s);
    hand = Lerp(RestingHand(Translated(home_, base), arm), cube_, s);
  } else if (f < carry_at) {
    base = Position(at_cube);
    hand = cube_;
  } else if (f < release_at) {
    const double s = Smooth((f - carry_at) / p.carry);
    base = Lerp(Position(at_cube), Position(at_slot), s);
    // Lifted over the table on the way, as a cube is carried.
    hand = Lerp(cube_, slot_, s) + Eigen::Vector3d(0.0, 0.0, 0.08 * std::sin(std::numbers::pi * s));
  } else if (f < return_at) {
    base = Position(at_slot);
    hand = slot_;
  } else {
    const double s = Smooth((f - return_at) / std::max(1e-9, 1.0 - return_at));
    base = Lerp(Position(at_slot), Position(home_), s);
    hand = Lerp(slot_, RestingHand(Translated(home_, base), arm), s);
  }
  return {Translated(home_, base), action::ReachTarget{hand, arm}};
}

}  // namespace tandem::cell
