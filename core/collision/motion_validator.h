#pragma once
// Checks a straight joint-space segment q0 -> q1 for collisions at a fixed resolution: the states
// q0 + t (q1 - q0) at t = k/n, k = 0..n, where n is the smallest count that keeps every joint's step at or
// below the resolution. A revolute step counts in radians; a prismatic step (the track) counts in metres
// times prismatic_weight, so that both bound how far the arm sweeps per step. When the checker has a sweep
// allowance (SafetyMargin), n is also large enough that no point of the robot or its load moves more than
// the allowance between a configuration of the segment and the nearest checked state (by the checker's
// SweepBound): a valid segment then keeps the checker's margin everywhere, not only at the checked states.
//
// States are checked endpoints first, then by bisection (midpoint, quarter points, ...), which finds a
// collision in a long segment after few checks; once one is found, the states before it are checked in
// order, so that the reported fraction is the first invalid one. Without a sweep allowance, resolution
// checking can miss a collision thinner than one step's sweep; so can it against margin-exempt entities.
//
// Thread safety: as its CollisionChecker; one validator per thread.

#include <span>
#include <vector>

#include "core/collision/collision_checker.h"

namespace tandem::collision {

struct MotionValidatorOptions {
  // Largest step of any joint between two checked states, in rad; > 0. 0.01 rad moves the UR5's tcp at
  // most about 1 cm at full reach.
  double resolution = 0.01;
  // Radians a metre of prismatic travel counts as. 1 rad/m: the UR5 reaches about 0.9 m, so a radian at
  // the shoulder sweeps the tcp about as far as a metre along the track.
  double prismatic_weight = 1.0;
};

// The outcome of one segment check.
struct MotionCheck {
  bool valid = true;
  double first_invalid_fraction = 1.0;  // t of the first invalid state; 1.0 when valid
  int states_checked = 0;               // collision checks spent
};

class MotionValidator {
 public:
  // `checker` must outlive the validator; its allowed objects, human and carried object apply.
  explicit MotionValidator(CollisionChecker& checker, const MotionValidatorOptions& options = {});

  // Checks every state of the segment, q0 and q1 included. q0 and q1 have one position per joint.
  MotionCheck Check(std::span<const double> q0, std::span<const double> q1);

  // Number of steps n the segment is cut into (at least 1).
  int NumSteps(std::span<const double> q0, std::span<const double> q1) const;

 private:
  CollisionChecker& checker_;
  MotionValidatorOptions options_;
  std::vector<double> weights_;  // per joint: 1 (revolute, continuous) or prismatic_weight
  std::vector<double> q_;        // the state being checked
};

}  // namespace tandem::collision
