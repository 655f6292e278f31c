#pragma once
// The simulated human's body through a pick-and-place: it steps along the table to stand in front of the
// cube, reaches for it, grasps, steps and carries it to the slot, releases it and goes back to where it
// stood, in the time drawn for the task. The postures are those of core/action's mannequin, so the robot's
// monitoring and the planners see one body.

#include <optional>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "core/action/human_posture.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_types.h"
#include "core/model/scene.h"

namespace tandem::cell {

// The phases of a task as fractions of its duration: reach, grasp, carry, release, return.
struct HumanTaskPhases {
  double reach = 0.30;
  double grasp = 0.10;
  double carry = 0.30;
  double release = 0.10;  // the rest of the time returns
};

struct HumanMotionOptions {
  action::HumanBody body;
  HumanTaskPhases phases;
  // How far the human steps sideways from where it stands, at most, metres.
  double max_step_m = 0.35;
  // How far it steps forward (towards the table) to reach, metres: to the table's edge from where the
  // cell's human stands.
  double forward_step_m = 0.15;
};

// Where the human is at one instant: its base (what SetHumanState publishes) and its capsules.
struct HumanSnapshot {
  model::HumanState base;
  std::vector<collision::HumanCapsule> capsules;
};

// The cube the simulated human takes: of `candidates` (free cubes it may use), the nearest to where it
// stands, the first of equally near ones; nullptr when there is none. The cell and the synergy estimate
// both take this one, so the estimate measures the motion the cell will make.
const model::Object* CubeTheHumanTakes(const std::vector<const model::Object*>& candidates,
                                       const model::HumanState& human);

// Standing at `home` with both arms hanging.
HumanSnapshot IdleHuman(const model::HumanState& home, const HumanMotionOptions& options = {});

// Where the human stands and what its hand reaches for at one instant.
struct HumanReach {
  model::HumanState base;
  action::ReachTarget target;
};

class HumanTaskMotion {
 public:
  // From `home` to the cube at `cube` (cell frame), to the slot at `slot`, and back, in `duration_s` > 0.
  HumanTaskMotion(const model::HumanState& home, const Eigen::Vector3d& cube, const Eigen::Vector3d& slot,
                  double duration_s, const HumanMotionOptions& options = {});

  // The human `elapsed_s` into the task (clamped to [0, duration]).
  HumanSnapshot At(double elapsed_s) const;
  // The same, its reach held back where it would touch the robot standing at `q`, as a person's arm stops
  // short of a robot in its way (action::HumanPostureClearOf; `checker` is left holding the result).
  HumanSnapshot AtClearOf(double elapsed_s, collision::CollisionChecker& checker, std::span<const double> q) const;
  HumanReach ReachAt(double elapsed_s) const;
  double duration_s() const { return duration_s_; }

 private:
  // The base stepped sideways (along the human's left axis) towards `point`, as far as max_step_m, and
  // forward_step_m forward.
  model::HumanState StandingBefore(const Eigen::Vector3d& point) const;
  // The hand's resting point (arm hanging) of the arm that reaches for `point`, from `base`.
  Eigen::Vector3d RestingHand(const model::HumanState& base, action::Arm arm) const;

  model::HumanState home_;
  Eigen::Vector3d cube_;
  Eigen::Vector3d slot_;
  double duration_s_;
  HumanMotionOptions options_;
};

}  // namespace tandem::cell
