#include "core/action/human_posture.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "absl/status/status.h"
#include "core/common/quote.h"
#include "core/common/str_cat.h"
#include "core/model/eigen_pose.h"

namespace tandem::action {
namespace {

// The capsule whose segment runs from a to b (FCL's capsule: z axis, centred, length between the
// end-sphere centres).
collision::HumanCapsule Segment(std::string name, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius) {
  collision::HumanCapsule capsule;
  capsule.name = std::move(name);
  capsule.radius = radius;
  capsule.length = (b - a).norm();
  if (capsule.length > 0.0) {
    capsule.pose.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b - a).toRotationMatrix();
  }
  capsule.pose.translation() = 0.5 * (a + b);
  return capsule;
}

// The upper body leaned forward by `lean` about the hip, in the human's frame.
struct Torso {
  Eigen::Vector3d hip;
  Eigen::Vector3d up;  // along the torso
  Eigen::Vector3d left;
  Eigen::Vector3d Shoulder(const HumanBody& body, Arm arm) const {
    return hip + body.torso_length * up + (arm == Arm::kLeft ? 1.0 : -1.0) * body.shoulder_half_width * left;
  }
};

Torso Leaned(const HumanBody& body, double lean) {
  const Eigen::Vector3d up(std::sin(lean), 0.0, std::cos(lean));
  return {Eigen::Vector3d(0.0, 0.0, body.hip_height), up, Eigen::Vector3d::UnitY()};
}

double ArmLength(const HumanBody& body) { return body.upper_arm_length + body.forearm_length + body.hand_length; }

// The least lean that brings `target` within reach of the shoulder; else the one that comes closest.
double LeanFor(const HumanBody& body, const Eigen::Vector3d& target, Arm arm) {
  constexpr int kSteps = 80;  // 0.25 deg steps over 20 deg: finer than the capsules' accuracy matters
  double best_lean = 0.0;
  double best_gap = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= kSteps; ++i) {
    const double lean = body.max_lean_rad * i / kSteps;
    const double gap = (target - Leaned(body, lean).Shoulder(body, arm)).norm() - ArmLength(body);
    if (gap <= 0.0) return lean;
    if (gap < best_gap) best_gap = gap, best_lean = lean;
  }
  return best_lean;
}

// Appends the three capsules of one arm whose hand end point goes to `reach` (in the human's frame).
void AddArm(const HumanBody& body, const Torso& torso, Arm arm, const Eigen::Vector3d& reach,
            std::vector<collision::HumanCapsule>& capsules) {
  const std::string side = arm == Arm::kLeft ? "left_" : "right_";
  const Eigen::Vector3d shoulder = torso.Shoulder(body, arm);
  const double l1 = body.upper_arm_length;
  const double l2 = body.forearm_length + body.hand_length;  // straight wrist: forearm and hand in line
  Eigen::Vector3d to_reach = reach - shoulder;
  const double distance = std::clamp(to_reach.norm(), std::abs(l1 - l2) + 1e-6, l1 + l2);
  const Eigen::Vector3d u = to_reach.norm() > 1e-9 ? Eigen::Vector3d(to_reach.normalized()) : Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d end = shoulder + distance * u;
  // Elbow down and out, as a person's bends: the part of that direction across the shoulder-hand line.
  const Eigen::Vector3d outward = (arm == Arm::kLeft ? 1.0 : -1.0) * torso.left;
  Eigen::Vector3d bend = Eigen::Vector3d(0, 0, -1) + outward;
  bend -= bend.dot(u) * u;
  if (bend.norm() < 1e-9) bend = outward - outward.dot(u) * u;
  bend.normalize();
  const double along = (l1 * l1 - l2 * l2 + distance * distance) / (2.0 * distance);
  const double across = std::sqrt(std::max(0.0, l1 * l1 - along * along));
  const Eigen::Vector3d elbow = shoulder + along * u + across * bend;
  const Eigen::Vector3d wrist = elbow + (body.forearm_length / l2) * (end - elbow);
  capsules.push_back(Segment(side + "upper_arm", shoulder, elbow, body.upper_arm_radius));
  capsules.push_back(Segment(side + "forearm", elbow, wrist, body.forearm_radius));
  capsules.push_back(Segment(side + "hand", wrist, end, body.hand_radius));
}

}  // namespace

std::vector<collision::HumanCapsule> HumanPosture(const model::HumanState& human,
                                                  const std::optional<ReachTarget>& target, const HumanBody& body) {
  const Eigen::Isometry3d base = model::ToIsometry(human.pose);
  const std::optional<Eigen::Vector3d> local_target =
      target ? std::optional<Eigen::Vector3d>(base.inverse() * target->point) : std::nullopt;
  const double lean = local_target ? LeanFor(body, *local_target, target->arm) : 0.0;
  const Torso torso = Leaned(body, lean);

  std::vector<collision::HumanCapsule> capsules;
  const Eigen::Vector3d neck = torso.hip + body.torso_length * torso.up;
  // The torso's end spheres stay inside the hip-to-shoulder span.
  capsules.push_back(Segment("torso", torso.hip + body.torso_radius * torso.up, neck - 0.5 * body.torso_radius * torso.up,
                             body.torso_radius));
  const Eigen::Vector3d head = neck + body.neck_length * torso.up;
  capsules.push_back(Segment("head", head, head, body.head_radius));
  for (const Arm arm : {Arm::kRight, Arm::kLeft}) {
    const Eigen::Vector3d shoulder = torso.Shoulder(body, arm);
    const bool reaching = local_target && target->arm == arm;
    // A hanging arm points straight down, its hand end an arm's length below the shoulder.
    const Eigen::Vector3d reach = reaching ? *local_target : Eigen::Vector3d(shoulder - ArmLength(body) * Eigen::Vector3d::UnitZ());
    AddArm(body, torso, arm, reach, capsules);
  }
  for (collision::HumanCapsule& capsule : capsules) capsule.pose = base * capsule.pose;
  return capsules;
}

ReachTarget ReachFor(const model::HumanState& human, const Eigen::Vector3d& point) {
  const Eigen::Vector3d in_human = model::ToIsometry(human.pose).inverse() * point;
  return {point, in_human.y() > 0.0 ? Arm::kLeft : Arm::kRight};
}

std::vector<collision::HumanCapsule> HumanPostureClearOf(const model::HumanState& human, const ReachTarget& target,
                                                         collision::CollisionChecker& checker, std::span<const double> q,
                                                         const HumanBody& body) {
  std::vector<collision::HumanCapsule> reaching = HumanPosture(human, target, body);
  (void)checker.SetHumanCapsules({});  // an empty set: cannot fail
  if (!checker.IsValid(q)) {
    (void)checker.SetHumanCapsules(reaching);  // capsules of HumanPosture are well formed
    return reaching;
  }
  const Eigen::Isometry3d base = model::ToIsometry(human.pose);
  const Eigen::Vector3d hanging = base * (Leaned(body, 0.0).Shoulder(body, target.arm) - ArmLength(body) * Eigen::Vector3d::UnitZ());
  constexpr int kSteps = 10;
  for (int step = kSteps; step >= 0; --step) {
    const double fraction = static_cast<double>(step) / kSteps;
    std::vector<collision::HumanCapsule> posture =
        step == kSteps ? reaching : HumanPosture(human, ReachTarget{hanging + fraction * (target.point - hanging), target.arm}, body);
    (void)checker.SetHumanCapsules(posture);
    if (checker.IsValid(q)) return posture;
  }
  std::vector<collision::HumanCapsule> hanging_arms = HumanPosture(human, std::nullopt, body);
  (void)checker.SetHumanCapsules(hanging_arms);
  return hanging_arms;
}

absl::StatusOr<std::vector<collision::HumanCapsule>> HumanReachingForSlot(const model::Scene& scene,
                                                                         std::string_view slot_label,
                                                                         collision::CollisionChecker& checker,
                                                                         std::span<const double> q,
                                                                         const HumanBody& body) {
  const model::Slot* slot = model::FindSlot(scene, slot_label);
  if (slot == nullptr) return absl::NotFoundError(StrCat("slot ", Quoted(slot_label), " unknown"));
  const Eigen::Vector3d point = model::ToIsometry(slot->pose).translation();
  return HumanPostureClearOf(scene.human, ReachFor(scene.human, point), checker, q, body);
}

absl::StatusOr<std::vector<collision::HumanCapsule>> HumanForPlanning(const HumanPresence& presence,
                                                                     const model::Scene& scene,
                                                                     std::shared_ptr<const collision::CollisionWorld> world,
                                                                     std::span<const double> start,
                                                                     const collision::SafetyMargin& safety) {
  if (presence.absent) {
    if (!presence.reach_slot_label.empty()) {
      return absl::InvalidArgumentError(StrCat("human.reach_slot_label: ", Quoted(presence.reach_slot_label),
                                               " given with human.absent; give one or the other"));
    }
    return std::vector<collision::HumanCapsule>{};
  }
  // The margin towards the human only: how close the robot stands to the table or a cube is not the
  // human's to yield to.
  collision::CollisionChecker checker(std::move(world), safety);
  std::vector<std::string> statics;
  for (const model::Obstacle& o : scene.obstacles) statics.push_back(o.id);
  for (const model::Object& o : scene.objects) statics.push_back(o.id);
  if (auto s = checker.SetMarginExempt(statics); !s.ok()) return s;
  const bool free_alone = checker.IsValid(start);
  std::vector<collision::HumanCapsule> human;
  if (presence.reach_slot_label.empty()) {
    human = HumanPosture(scene.human);
  } else {
    auto reaching = HumanReachingForSlot(scene, presence.reach_slot_label, checker, start);
    if (!reaching.ok()) {
      return absl::Status(reaching.status().code(), StrCat("human.reach_slot_label: ", reaching.status().message()));
    }
    human = *std::move(reaching);
  }
  // A mannequin standing in the robot (e.g. a scene that never set its human) would fail every movement
  // with an invalid start; say what is wrong instead.
  if (auto s = checker.SetHumanCapsules(human); !s.ok()) return s;
  if (free_alone && !checker.IsValid(start)) {
    const auto& p = scene.human.pose.position;
    return absl::FailedPreconditionError(StrCat("human: the mannequin at the scene's human pose (", p.x, ", ", p.y, ", ",
                                                p.z, ") comes within the safety margin of the robot at its start; set it "
                                                "with SetHumanState, "
                                                "or plan with human.absent"));
  }
  return human;
}

}  // namespace tandem::action
