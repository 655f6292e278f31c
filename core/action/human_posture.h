#pragma once
// The human mannequin as collision capsules (torso, head, upper arms, forearms, hands) at its HumanState
// pose, optionally reaching with one hand for a point: goal generation checks the robot against it, and
// the simulated cell (core/cell/human_motion) moves the same body through its tasks.

#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_types.h"
#include "core/model/scene.h"

namespace tandem::action {

// Body dimensions, in metres, in the human's frame (x forward, y left, z up from the feet centre).
struct HumanBody {
  double hip_height = 0.90;         // the pivot the torso leans about (a 1.70 m person)
  double torso_length = 0.50;       // hip to the shoulder line
  double torso_radius = 0.15;
  double shoulder_half_width = 0.20;
  double head_radius = 0.10;
  double neck_length = 0.15;        // shoulder line to the head's centre
  double upper_arm_length = 0.30;
  double upper_arm_radius = 0.05;
  double forearm_length = 0.27;
  double forearm_radius = 0.04;
  double hand_length = 0.08;        // wrist to the hand's end point (the wrist kept straight)
  double hand_radius = 0.025;
  double max_lean_rad = 20.0 * std::numbers::pi / 180.0;  // forward lean that extends the reach
};

enum class Arm { kRight, kLeft };

// Where the reaching arm should put the end point of its hand (the centre of the hand capsule's far end
// sphere), in the cell frame, and with which arm.
struct ReachTarget {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Arm arm = Arm::kRight;
};

// A reach for `point` (cell frame) with the arm on its side: the left arm when the point lies left of the
// human's forward axis, else the right.
ReachTarget ReachFor(const model::HumanState& human, const Eigen::Vector3d& point);

// The reach for `target` held back where it would touch the robot standing at `q`, as a person's arm stops
// short of a robot in its way: the first of the postures reaching 100 %, 90 %, ... 0 % of the way from the
// hanging hand to the target that keeps clear of the robot, checked with `checker` (built on the scene's
// world; its human capsules are left set to the result). Hanging arms when none is clear; the full reach
// when the robot at `q` is in collision without the human too (there is nothing to yield to).
std::vector<collision::HumanCapsule> HumanPostureClearOf(const model::HumanState& human, const ReachTarget& target,
                                                         collision::CollisionChecker& checker, std::span<const double> q,
                                                         const HumanBody& body = {});

// The human of `scene` reaching for the centre of the slot `slot_label` with the arm on its side, held back
// clear of the robot at `q` as HumanPostureClearOf does (same `checker` contract). NOT_FOUND
// `slot "X" unknown`.
absl::StatusOr<std::vector<collision::HumanCapsule>> HumanReachingForSlot(const model::Scene& scene,
                                                                         std::string_view slot_label,
                                                                         collision::CollisionChecker& checker,
                                                                         std::span<const double> q,
                                                                         const HumanBody& body = {});

// The mannequin's capsules (cell frame), named "torso", "head", "right_upper_arm", "right_forearm",
// "right_hand", "left_upper_arm", "left_forearm", "left_hand". Without a target both arms hang. With one,
// the torso leans forward by the least angle (up to max_lean_rad) that brings the target within the arm's
// length, and the shoulder-elbow-wrist chain puts the hand's end point on it, the elbow bent down and out;
// a target out of reach is approached as far as the stretched arm goes along the line from the shoulder.
std::vector<collision::HumanCapsule> HumanPosture(const model::HumanState& human,
                                                  const std::optional<ReachTarget>& target = std::nullopt,
                                                  const HumanBody& body = {});

// Whether and how the human is in the cell while the robot plans.
struct HumanPresence {
  bool absent = false;           // nobody to keep clear of
  std::string reach_slot_label;  // reaching for this slot; empty: standing with the arms hanging
};

// The mannequin the robot must keep clear of when it starts at `start` in `world` (the scene's): nothing
// when absent, hanging arms, or the reach for a slot held back clear of the robot by the safety margin
// (`safety`, as the planner keeps it). INVALID_ARGUMENT for absent with a slot; NOT_FOUND naming an
// unknown slot; FAILED_PRECONDITION when the mannequin at the scene's human pose comes within the margin of
// the robot at its start (every movement would start in collision).
absl::StatusOr<std::vector<collision::HumanCapsule>> HumanForPlanning(const HumanPresence& presence,
                                                                     const model::Scene& scene,
                                                                     std::shared_ptr<const collision::CollisionWorld> world,
                                                                     std::span<const double> start,
                                                                     const collision::SafetyMargin& safety = {});

}  // namespace tandem::action
