#include "core/motion/time_parametrization.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "core/common/str_cat.h"

namespace tandem::motion {
namespace {

using Eigen::VectorXd;

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Consecutive waypoints closer than this (joint units) are one point: a zero-length segment has no direction.
constexpr double kSamePointDistance = 1e-12;
// Corners turning by less than this (rad) are straight: the blend would be a huge circle, numerically a line.
constexpr double kStraightAngle = 1e-9;
// Corners turning by more than pi minus this (rad) are reversals: the blend radius tends to 0 and its
// centre to infinity, so instead the robot stops at the corner.
constexpr double kReversalAngle = 1e-6;
// The phase plane is integrated on a grid of path steps: about this many over the whole path, at least
// kMinLineSteps per line and kMinBlendSteps per blend, except on a line from rest to rest, whose grid has
// its nodes at the profile's switching points (RestToRestSwitches). Blends get more because the tangent turns along
// them while the limits are only enforced at the start, middle and end of each step; 48 steps turn the
// tangent by at most pi / 48 each, which keeps the excess between checked points of order
// (pi / 96)^2 / 8 ~ 1e-4 of the limits (measured: below 3e-4).
constexpr double kPathSteps = 2000.0;
constexpr int kMinLineSteps = 4;
constexpr int kMinBlendSteps = 48;
// A joint whose path tangent component is below this does not move along the path there: its acceleration
// comes from the curvature alone, which bounds the path speed on its own.
constexpr double kTinyTangent = 1e-12;

// One piece of the path, parametrized by arc length s in [0, length]: a line or a circular arc.
struct Segment {
  bool circular = false;
  double length = 0.0;
  VectorXd origin;  // the segment's start
  VectorXd u;       // line: unit direction; arc: unit vector from the circle's centre to the arc's start
  VectorXd v;       // arc: unit tangent at its start, orthogonal to u
  double radius = 0.0;

  VectorXd Position(double s) const {
    if (!circular) return origin + s * u;
    // Relative to the start, not the centre: nearly straight corners have huge radii, and
    // centre + radius * cos would lose the position to cancellation.
    const double angle = s / radius;
    return origin + radius * std::sin(angle) * v - 2.0 * radius * std::pow(std::sin(angle / 2.0), 2) * u;
  }
  // df/ds, a unit vector because s is arc length.
  VectorXd Tangent(double s) const {
    if (!circular) return u;
    const double angle = s / radius;
    return -std::sin(angle) * u + std::cos(angle) * v;
  }
  // d2f/ds2: zero on a line, towards the centre with norm 1 / radius on an arc.
  VectorXd Curvature(double s) const {
    if (!circular) return VectorXd::Zero(u.size());
    const double angle = s / radius;
    return -(std::cos(angle) * u + std::sin(angle) * v) / radius;
  }
};

// The differentiable path: segments in order, and for each whether the robot must stop where it starts
// (a corner left unblended, where the tangent jumps).
struct Path {
  std::vector<Segment> segments;
  std::vector<bool> stop_at_start;
};

Segment MakeLine(const VectorXd& from, const VectorXd& to) {
  Segment line;
  line.origin = from;
  line.length = (to - from).norm();
  line.u = line.length > 0.0 ? VectorXd((to - from) / line.length) : VectorXd::Zero(from.size());
  return line;
}

// Builds the polyline through `points` (no two consecutive equal) with each corner replaced by the
// circular arc tangent to both its segments that passes at most `max_deviation` from the corner, as in
// Kunz & Stilman. The arc may use at most half of each segment so neighbouring blends never
// overlap.
Path BuildPath(const std::vector<VectorXd>& points, double max_deviation) {
  Path path;
  bool stop_pending = false;
  auto append = [&](Segment segment) {
    if (segment.length <= kSamePointDistance) {
      // A vanishing arc still turns the tangent: stop there rather than jump.
      stop_pending = stop_pending || segment.circular;
      return;
    }
    path.segments.push_back(std::move(segment));
    path.stop_at_start.push_back(stop_pending);
    stop_pending = false;
  };
  VectorXd current = points.front();
  for (std::size_t i = 1; i + 1 < points.size(); ++i) {
    const VectorXd in = points[i] - points[i - 1];
    const VectorXd out = points[i + 1] - points[i];
    const VectorXd in_direction = in.normalized();
    const VectorXd out_direction = out.normalized();
    // Turning angle via atan2: acos of the dot product is inaccurate (~1e-8) for nearly straight corners.
    const double angle =
        2.0 * std::atan2((out_direction - in_direction).norm(), (out_direction + in_direction).norm());
    if (angle < kStraightAngle) continue;  // the line from `current` runs on through this point
    if (angle > std::numbers::pi - kReversalAngle || max_deviation == 0.0) {
      append(MakeLine(current, points[i]));
      current = points[i];
      stop_pending = true;
      continue;
    }
    const double half = angle / 2.0;
    // Distance from the corner to the blend's ends. The deviation bound is delta sin(a/2) / (1 - cos(a/2));
    // 1 - cos(x) is written 2 sin^2(x/2) because it cancels badly for small angles.
    const double deviation_bound = max_deviation * std::sin(half) / (2.0 * std::pow(std::sin(half / 2.0), 2));
    const double reach = std::min({in.norm() / 2.0, out.norm() / 2.0, deviation_bound});
    const double radius = reach / std::tan(half);
    const VectorXd start = points[i] - reach * in_direction;
    // The centre lies from the start along the part of the turn orthogonal to the incoming direction.
    const VectorXd turn = out_direction - in_direction;
    const VectorXd towards_centre = (turn - turn.dot(in_direction) * in_direction).normalized();
    append(MakeLine(current, start));
    Segment arc;
    arc.circular = true;
    arc.origin = start;
    arc.u = -towards_centre;
    arc.v = in_direction;
    arc.radius = radius;
    arc.length = angle * radius;
    append(std::move(arc));
    current = points[i] + reach * out_direction;
  }
  append(MakeLine(current, points.back()));
  return path;
}

// Path derivatives at one point of a grid step, taken on the step's own segment so that the one-sided
// values at a blend boundary (where the curvature jumps) are used on each side.
struct PathPoint {
  VectorXd tangent;
  VectorXd curvature;
};

// One step of the phase-plane grid: from s0 to s1 (local to `segment`), ds = s1 - s0.
struct GridStep {
  int segment = 0;
  double s0 = 0.0;
  double ds = 0.0;
  PathPoint begin;
  PathPoint end;
  // The limits are also checked halfway: on a blend the tangent turns between the ends.
  PathPoint middle;
};

// The largest s_dot^2 at which the velocity limits hold for this path tangent.
double VelocityLimitSquared(const VectorXd& tangent, const TimeParametrizationOptions& options) {
  double limit = kInfinity;
  for (Eigen::Index i = 0; i < tangent.size(); ++i) {
    if (tangent[i] != 0.0) limit = std::min(limit, std::pow(options.max_velocity[i] / tangent[i], 2));
  }
  return limit;
}

// Where the time-optimal profile of a line from rest to rest switches, as arc lengths strictly inside it:
// the constraints are the same all along a line (a constant path acceleration bound and speed cap), so it
// accelerates at the bound to the cap or to half way, cruises, and brakes symmetrically. Grid nodes there
// make the phase-plane integration exact with two or three steps.
std::vector<double> RestToRestSwitches(const Segment& line, const TimeParametrizationOptions& options) {
  double acceleration = kInfinity;  // of s
  for (Eigen::Index i = 0; i < line.u.size(); ++i) {
    if (std::abs(line.u[i]) > kTinyTangent) acceleration = std::min(acceleration, options.max_acceleration[i] / std::abs(line.u[i]));
  }
  const double cap = VelocityLimitSquared(line.u, options);
  // Accelerating from rest over s reaches s_dot^2 = 2 a s.
  const double cruise_from = cap / (2.0 * acceleration);
  if (!(cruise_from < line.length / 2.0 * (1.0 - 1e-9))) return {line.length / 2.0};
  return {cruise_from, line.length - cruise_from};
}

std::vector<GridStep> BuildGrid(const Path& path, const TimeParametrizationOptions& options) {
  double total_length = 0.0;
  for (const Segment& segment : path.segments) total_length += segment.length;
  const double target_step = total_length / kPathSteps;
  std::vector<GridStep> grid;
  for (std::size_t j = 0; j < path.segments.size(); ++j) {
    const Segment& segment = path.segments[j];
    const bool rest_to_rest = !segment.circular && (j == 0 || path.stop_at_start[j]) &&
                              (j + 1 == path.segments.size() || path.stop_at_start[j + 1]);
    std::vector<double> nodes = {0.0};
    if (rest_to_rest) {
      for (double s : RestToRestSwitches(segment, options)) nodes.push_back(s);
    } else {
      const int min_steps = segment.circular ? kMinBlendSteps : kMinLineSteps;
      const int steps = std::max(min_steps, static_cast<int>(std::ceil(segment.length / target_step)));
      for (int k = 1; k < steps; ++k) nodes.push_back(segment.length * k / steps);
    }
    nodes.push_back(segment.length);
    for (std::size_t k = 0; k + 1 < nodes.size(); ++k) {
      GridStep step;
      step.segment = static_cast<int>(j);
      step.s0 = nodes[k];
      step.ds = nodes[k + 1] - nodes[k];
      step.begin = {segment.Tangent(step.s0), segment.Curvature(step.s0)};
      step.end = {segment.Tangent(nodes[k + 1]), segment.Curvature(nodes[k + 1])};
      step.middle = {segment.Tangent(step.s0 + step.ds / 2.0), segment.Curvature(step.s0 + step.ds / 2.0)};
      grid.push_back(std::move(step));
    }
  }
  return grid;
}

// The maximum velocity curve at one path point, as s_dot^2: the largest path speed at which the velocity
// limits hold and some s_ddot satisfies all acceleration limits (Kunz & Stilman's acceleration and
// velocity limit curves). The acceleration part is infinite on lines, where the curvature is zero; on a
// blend it is the tightest pair of joints whose curvature-induced accelerations must be cancelled by one
// common s_ddot.
double MaxPathSpeedSquared(const PathPoint& point, const TimeParametrizationOptions& options) {
  const VectorXd& p = point.tangent;
  const VectorXd& c = point.curvature;
  double limit = VelocityLimitSquared(p, options);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double a = options.max_acceleration[i];
    if (std::abs(p[i]) <= kTinyTangent) {
      if (c[i] != 0.0) limit = std::min(limit, a / std::abs(c[i]));
      continue;
    }
    for (Eigen::Index j = i + 1; j < p.size(); ++j) {
      if (std::abs(p[j]) <= kTinyTangent) continue;
      const double spread = std::abs(c[i] / p[i] - c[j] / p[j]);
      if (spread == 0.0) continue;
      const double reach = a / std::abs(p[i]) + options.max_acceleration[j] / std::abs(p[j]);
      limit = std::min(limit, reach / spread);
    }
  }
  return limit;
}

// One joint's acceleration limit at one point of a grid step, in the step's end speeds x0 = s_dot^2 at its
// start and x1 at its end: |alpha x0 + beta x1| <= a. A step has constant s_ddot = (x1 - x0) / (2 ds), so
// x = s_dot^2 is linear in s along it and the acceleration p s_ddot + c x is linear in (x0, x1).
struct Row {
  double alpha;
  double beta;
  double a;
};

// The rows of a step, at its start, middle and end: the tangent turns along a blend.
void StepRows(const GridStep& step, const TimeParametrizationOptions& options, std::vector<Row>& rows) {
  rows.clear();
  const double k = 1.0 / (2.0 * step.ds);
  for (const auto& [point, w] : {std::pair{&step.begin, 0.0}, {&step.middle, 0.5}, {&step.end, 1.0}}) {
    for (Eigen::Index i = 0; i < point->tangent.size(); ++i) {
      const double p = point->tangent[i];
      const double c = point->curvature[i];
      rows.push_back({c * (1.0 - w) - p * k, p * k + c * w, options.max_acceleration[i]});
    }
  }
}

// The end speeds x1 in [0, cap] that the rows allow after start speed x0, as [low, high]; empty when
// low > high.
std::pair<double, double> FeasibleEnd(const std::vector<Row>& rows, double x0, double cap) {
  double low = 0.0;
  double high = cap;
  for (const Row& row : rows) {
    const double rest = row.alpha * x0;
    if (row.beta == 0.0) {
      if (std::abs(rest) > row.a) return {1.0, 0.0};
      continue;
    }
    const double bound1 = (-row.a - rest) / row.beta;
    const double bound2 = (row.a - rest) / row.beta;
    low = std::max(low, std::min(bound1, bound2));
    high = std::min(high, std::max(bound1, bound2));
  }
  return {low, high};
}

// Relative slack when testing feasibility: rounding must not make a boundary point infeasible.
constexpr double kFeasibilitySlack = 1e-12;
constexpr int kBisectionSteps = 60;

// The largest start speed x0 in [0, cap] from which some end speed in [0, end_cap] is reachable. The
// reachable x0 form an interval containing 0 (the step's constraints are convex in (x0, x1) and (0, 0) is
// feasible), so bisection finds its top.
double LargestStart(const std::vector<Row>& rows, double cap, double end_cap) {
  auto reachable = [&](double x0) {
    const auto [low, high] = FeasibleEnd(rows, x0, end_cap);
    return low <= high + kFeasibilitySlack * std::abs(high);
  };
  if (reachable(cap)) return cap;
  double lo = 0.0;
  double hi = cap;
  for (int i = 0; i < kBisectionSteps; ++i) {
    const double mid = (lo + hi) / 2.0;
    (reachable(mid) ? lo : hi) = mid;
  }
  return lo;
}

// The maximum velocity curve at every grid node (node k starts step k; node N ends the path). At a
// segment boundary the curve jumps (the curvature does), and the node takes the lower side: these
// discontinuities are the switching points where the profile must touch down (as in Kunz & Stilman).
std::vector<double> MaxVelocityCurve(const Path& path, const std::vector<GridStep>& grid,
                                     const TimeParametrizationOptions& options) {
  std::vector<double> curve(grid.size() + 1, kInfinity);
  for (std::size_t k = 0; k < grid.size(); ++k) {
    const GridStep& step = grid[k];
    curve[k] = std::min(curve[k], MaxPathSpeedSquared(step.begin, options));
    curve[k + 1] = std::min(curve[k + 1], MaxPathSpeedSquared(step.end, options));
    const double middle = VelocityLimitSquared(step.middle.tangent, options);
    curve[k] = std::min(curve[k], middle);
    curve[k + 1] = std::min(curve[k + 1], middle);
    if (step.s0 == 0.0 && path.stop_at_start[step.segment]) curve[k] = 0.0;
  }
  curve.front() = 0.0;  // start at rest
  curve.back() = 0.0;   // end at rest
  return curve;
}

// The time-optimal s_dot^2 at every node. Backward integration from the end at the hardest braking,
// clamped to the maximum velocity curve, gives at every node the fastest speed from which the robot can
// still brake in time (every node where it is clamped is a switching point that a backward trajectory
// starts from, so these need no separate search). Forward integration from the start at the hardest
// acceleration, clamped to that bound, then gives the profile. Integrating x = s_dot^2 over s (linear in
// s under constant s_ddot) rather than over time makes the integration exact on lines.
std::vector<double> PhasePlaneProfile(const std::vector<GridStep>& grid, const std::vector<double>& curve,
                                      const TimeParametrizationOptions& options) {
  std::vector<double> brake = curve;
  std::vector<Row> rows;
  for (std::size_t k = grid.size(); k-- > 0;) {
    StepRows(grid[k], options, rows);
    brake[k] = LargestStart(rows, brake[k], brake[k + 1]);
  }
  std::vector<double> x(curve.size(), 0.0);
  for (std::size_t k = 0; k < grid.size(); ++k) {
    StepRows(grid[k], options, rows);
    const auto [low, high] = FeasibleEnd(rows, x[k], brake[k + 1]);
    // low > high only by rounding: the braking bound guarantees a feasible end speed.
    x[k + 1] = std::max(high, std::min(low, brake[k + 1]));
  }
  return x;
}

absl::Status CheckLimits(const std::vector<double>& values, const char* name, std::size_t joints) {
  if (values.size() != joints) {
    return absl::InvalidArgumentError(
        StrCat("options.", name, " has ", values.size(), " entries, the waypoints have ", joints, " joints"));
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]) || values[i] <= 0.0) {
      return absl::InvalidArgumentError(
          StrCat("options.", name, "[", i, "] = ", values[i], " must be positive and finite"));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckInput(const std::vector<std::vector<double>>& waypoints,
                        const TimeParametrizationOptions& options) {
  if (waypoints.empty()) return absl::InvalidArgumentError("waypoints is empty: need at least 1 waypoint");
  const std::size_t joints = waypoints.front().size();
  if (joints == 0) return absl::InvalidArgumentError("waypoints[0] has no joints");
  for (std::size_t w = 0; w < waypoints.size(); ++w) {
    if (waypoints[w].size() != joints) {
      return absl::InvalidArgumentError(
          StrCat("waypoints[", w, "] has ", waypoints[w].size(), " joints, waypoints[0] has ", joints));
    }
    for (std::size_t i = 0; i < joints; ++i) {
      if (!std::isfinite(waypoints[w][i])) {
        return absl::InvalidArgumentError(
            StrCat("waypoints[", w, "][", i, "] = ", waypoints[w][i], " is not finite"));
      }
    }
  }
  if (absl::Status status = CheckLimits(options.max_velocity, "max_velocity", joints); !status.ok())
    return status;
  if (absl::Status status = CheckLimits(options.max_acceleration, "max_acceleration", joints); !status.ok()) {
    return status;
  }
  if (!std::isfinite(options.max_deviation) || options.max_deviation < 0.0) {
    return absl::InvalidArgumentError(
        StrCat("options.max_deviation = ", options.max_deviation, " must be non-negative and finite"));
  }
  if (!std::isfinite(options.sample_period_s) || options.sample_period_s <= 0.0) {
    return absl::InvalidArgumentError(
        StrCat("options.sample_period_s = ", options.sample_period_s, " must be positive and finite"));
  }
  return absl::OkStatus();
}

std::vector<double> ToStd(const VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// Samples the profile: within a grid step s_ddot is constant, so s and s_dot follow in closed form.
Trajectory Sample(const Path& path, const std::vector<GridStep>& grid, const std::vector<double>& x,
                  const std::vector<double>& node_times, const TimeParametrizationOptions& options) {
  Trajectory trajectory;
  trajectory.duration_s = node_times.back();
  std::size_t k = 0;
  // A periodic sample this close to the end would duplicate the final one and wreck finite differences.
  const double end_margin = 1e-6 * options.sample_period_s;
  for (long m = 0;; ++m) {
    const double t = static_cast<double>(m) * options.sample_period_s;
    if (t >= trajectory.duration_s - end_margin) break;
    while (k + 1 < grid.size() && node_times[k + 1] <= t) ++k;
    const GridStep& step = grid[k];
    const double speed0 = std::sqrt(x[k]);
    const double s_ddot = (x[k + 1] - x[k]) / (2.0 * step.ds);
    const double tau = t - node_times[k];
    const double s =
        std::clamp(step.s0 + speed0 * tau + 0.5 * s_ddot * tau * tau, step.s0, step.s0 + step.ds);
    const double s_dot = std::max(0.0, speed0 + s_ddot * tau);
    const Segment& segment = path.segments[step.segment];
    trajectory.samples.push_back({ToStd(segment.Position(s)), ToStd(segment.Tangent(s) * s_dot), t});
  }
  return trajectory;
}

}  // namespace

absl::StatusOr<Trajectory> ParametrizeTimeOptimal(const std::vector<std::vector<double>>& waypoints,
                                                  const TimeParametrizationOptions& options) {
  if (absl::Status status = CheckInput(waypoints, options); !status.ok()) return status;
  const std::size_t joints = waypoints.front().size();
  std::vector<VectorXd> points;
  for (const std::vector<double>& waypoint : waypoints) {
    VectorXd point = Eigen::Map<const VectorXd>(waypoint.data(), static_cast<Eigen::Index>(joints));
    if (points.empty() || (point - points.back()).norm() > kSamePointDistance)
      points.push_back(std::move(point));
  }
  const std::vector<double> zero(joints, 0.0);
  if (points.size() == 1) return Trajectory{{{waypoints.front(), zero, 0.0}}, 0.0};

  const Path path = BuildPath(points, options.max_deviation);
  // Only sub-picometre steps: nothing to move along.
  if (path.segments.empty()) return Trajectory{{{waypoints.front(), zero, 0.0}}, 0.0};
  const std::vector<GridStep> grid = BuildGrid(path, options);
  const std::vector<double> x = PhasePlaneProfile(grid, MaxVelocityCurve(path, grid, options), options);

  std::vector<double> node_times(x.size(), 0.0);
  for (std::size_t k = 0; k < grid.size(); ++k) {
    const double speed_sum = std::sqrt(x[k]) + std::sqrt(x[k + 1]);
    if (!(speed_sum > 0.0)) {
      return absl::InternalError(
          StrCat("time parametrization stalled at grid step ", k, " of ", grid.size()));
    }
    node_times[k + 1] = node_times[k] + 2.0 * grid[k].ds / speed_sum;
  }
  Trajectory trajectory = Sample(path, grid, x, node_times, options);
  // Exact ends: the path's own end points carry rounding from the blend geometry.
  trajectory.samples.front().positions = waypoints.front();
  trajectory.samples.front().velocities = zero;
  trajectory.samples.push_back({waypoints.back(), zero, trajectory.duration_s});
  return trajectory;
}

}  // namespace tandem::motion
