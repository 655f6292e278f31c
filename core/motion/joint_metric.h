#pragma once
// The joint-space metric of the planners: Euclidean, with a prismatic joint's metres multiplied by
// `prismatic_weight` (MovementPlanningOptions::prismatic_weight) so that a metre of track weighs like that
// many radians of arm. It is the path cost of every movement (rad), the straight-line lower bound of any
// path between two configurations, and the "closest goal" of the single-goal baseline.

#include <cmath>
#include <span>
#include <vector>

#include "core/robot/robot_model.h"

namespace tandem::motion {

class JointMetric {
 public:
  JointMetric(const std::vector<robot::Joint>& joints, double prismatic_weight) {
    for (const robot::Joint& joint : joints) {
      weights_.push_back(joint.type == robot::JointType::kPrismatic ? prismatic_weight : 1.0);
    }
  }

  // state coordinate = q * weight
  const std::vector<double>& weights() const { return weights_; }

  // a and b have one position per joint.
  double Distance(std::span<const double> a, std::span<const double> b) const {
    double sum = 0.0;
    for (size_t i = 0; i < weights_.size(); ++i) {
      const double d = (a[i] - b[i]) * weights_[i];
      sum += d * d;
    }
    return std::sqrt(sum);
  }

  // The length of the polyline through `waypoints`.
  double Length(const std::vector<std::vector<double>>& waypoints) const {
    double length = 0.0;
    for (size_t i = 1; i < waypoints.size(); ++i) length += Distance(waypoints[i - 1], waypoints[i]);
    return length;
  }

 private:
  std::vector<double> weights_;
};

}  // namespace tandem::motion
