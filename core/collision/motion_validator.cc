#include "core/collision/motion_validator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <utility>

namespace tandem::collision {

MotionValidator::MotionValidator(CollisionChecker& checker, const MotionValidatorOptions& options)
    : checker_(checker), options_(options) {
  for (const robot::Joint& joint : checker.world().robot().joints()) {
    weights_.push_back(joint.type == robot::JointType::kPrismatic ? options.prismatic_weight : 1.0);
  }
  q_.resize(weights_.size());
}

int MotionValidator::NumSteps(std::span<const double> q0, std::span<const double> q1) const {
  double longest = 0.0;
  for (size_t i = 0; i < weights_.size(); ++i) longest = std::max(longest, weights_[i] * std::abs(q1[i] - q0[i]));
  // A rounding error beyond a whole number of steps does not cost one more.
  double steps = std::ceil(longest / options_.resolution - 1e-9);
  // Every configuration of the segment lies within half a step of a checked state; at a step of twice the
  // allowance no point of the robot or its load has moved farther than the allowance from where it was
  // checked with the padding, so the margin holds in between.
  if (const double allowance = checker_.safety_margin().sweep_allowance_m; allowance > 0.0) {
    steps = std::max(steps, std::ceil(checker_.SweepBound(q0, q1) / (2 * allowance) - 1e-9));
  }
  // A segment a caller could send across the whole joint range stays countable.
  return static_cast<int>(std::clamp(steps, 1.0, 1e7));
}

MotionCheck MotionValidator::Check(std::span<const double> q0, std::span<const double> q1) {
  const int n = NumSteps(q0, q1);
  MotionCheck result;
  enum : std::uint8_t { kUnchecked, kValid, kInvalid };
  std::vector<std::uint8_t> status(n + 1, kUnchecked);
  auto valid_at = [&](int k) {
    const double t = static_cast<double>(k) / n;
    for (size_t i = 0; i < q_.size(); ++i) q_[i] = q0[i] + t * (q1[i] - q0[i]);
    ++result.states_checked;
    status[k] = checker_.IsValid(q_) ? kValid : kInvalid;
    return status[k] == kValid;
  };

  // Endpoints, then bisection until a state fails or all are valid.
  int invalid = -1;
  if (!valid_at(0)) invalid = 0;
  if (invalid < 0 && !valid_at(n)) invalid = n;
  std::deque<std::pair<int, int>> intervals;
  if (n > 1) intervals.emplace_back(0, n);
  while (invalid < 0 && !intervals.empty()) {
    const auto [lo, hi] = intervals.front();
    intervals.pop_front();
    const int mid = (lo + hi) / 2;
    if (!valid_at(mid)) invalid = mid;
    if (mid - lo > 1) intervals.emplace_back(lo, mid);
    if (hi - mid > 1) intervals.emplace_back(mid, hi);
  }
  if (invalid < 0) return result;

  // The first invalid state lies at or before the one found.
  for (int k = 1; k < invalid; ++k) {
    if (status[k] == kInvalid || (status[k] == kUnchecked && !valid_at(k))) {
      invalid = k;
      break;
    }
  }
  result.valid = false;
  result.first_invalid_fraction = static_cast<double>(invalid) / n;
  return result;
}

}  // namespace tandem::collision
