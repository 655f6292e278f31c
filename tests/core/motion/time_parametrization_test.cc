#include "core/motion/time_parametrization.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <iostream>
#include <random>
#include <vector>

namespace tandem::motion {
namespace {

using Eigen::VectorXd;
using ::testing::HasSubstr;

// The limits are enforced at the start, middle and end of every phase-plane grid step; on a blend the
// tangent turns in between, by at most pi / 48 per step, so the true values may exceed a limit by a
// fraction of order (pi / 96)^2 / 8 ~ 1e-4 (measured: 2.8e-4 for acceleration, sampled at 0.1 ms, over
// 200 random 7-joint paths; 2e-5 for velocity). Finite differences of sampled velocities are averages of
// the true acceleration over a sample gap (mean value theorem), so they never exceed its maximum and need
// no allowance of their own beyond rounding: a velocity rounding error of ~1e-15 over the shortest gap
// (1e-6 sample periods) is ~1e-7, inside kAbsoluteTolerance.
constexpr double kVelocityTolerance = 1e-3;      // relative
constexpr double kAccelerationTolerance = 1e-3;  // relative
constexpr double kAbsoluteTolerance = 1e-6;

VectorXd ToEigen(const std::vector<double>& v) {
  return Eigen::Map<const VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

TimeParametrizationOptions Limits(std::vector<double> velocity, std::vector<double> acceleration) {
  TimeParametrizationOptions options;
  options.max_velocity = std::move(velocity);
  options.max_acceleration = std::move(acceleration);
  return options;
}

// Distance from q to the polyline through `waypoints`.
double DistanceToPolyline(const VectorXd& q, const std::vector<std::vector<double>>& waypoints) {
  double best = (q - ToEigen(waypoints.front())).norm();
  for (std::size_t i = 1; i < waypoints.size(); ++i) {
    const VectorXd a = ToEigen(waypoints[i - 1]);
    const VectorXd ab = ToEigen(waypoints[i]) - a;
    const double length_squared = ab.squaredNorm();
    const double t = length_squared > 0.0 ? std::clamp((q - a).dot(ab) / length_squared, 0.0, 1.0) : 0.0;
    best = std::min(best, (q - a - t * ab).norm());
  }
  return best;
}

// Checks every property the trajectory promises for these waypoints and options.
void ExpectValid(const Trajectory& trajectory, const std::vector<std::vector<double>>& waypoints,
                 const TimeParametrizationOptions& options) {
  const std::vector<TrajectorySample>& samples = trajectory.samples;
  ASSERT_FALSE(samples.empty());
  const std::vector<double> zero(waypoints.front().size(), 0.0);
  EXPECT_EQ(samples.front().positions, waypoints.front());
  EXPECT_EQ(samples.front().velocities, zero);
  EXPECT_EQ(samples.front().time_s, 0.0);
  EXPECT_EQ(samples.back().positions, waypoints.back());
  EXPECT_EQ(samples.back().velocities, zero);
  EXPECT_EQ(samples.back().time_s, trajectory.duration_s);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const TrajectorySample& sample = samples[k];
    ASSERT_EQ(sample.positions.size(), zero.size());
    ASSERT_EQ(sample.velocities.size(), zero.size());
    EXPECT_LE(DistanceToPolyline(ToEigen(sample.positions), waypoints), options.max_deviation + 1e-9)
        << "sample " << k;
    for (std::size_t i = 0; i < zero.size(); ++i) {
      EXPECT_LE(std::abs(sample.velocities[i]),
                options.max_velocity[i] * (1.0 + kVelocityTolerance) + kAbsoluteTolerance)
          << "sample " << k << " joint " << i;
    }
    if (k == 0) continue;
    const TrajectorySample& previous = samples[k - 1];
    const double dt = sample.time_s - previous.time_s;
    ASSERT_GT(dt, 0.0) << "sample " << k;
    EXPECT_LE(dt, options.sample_period_s * (1.0 + 1e-5));  // the final sample may trail by a hair
    for (std::size_t i = 0; i < zero.size(); ++i) {
      const double acceleration = (sample.velocities[i] - previous.velocities[i]) / dt;
      EXPECT_LE(std::abs(acceleration),
                options.max_acceleration[i] * (1.0 + kAccelerationTolerance) + kAbsoluteTolerance)
          << "sample " << k << " joint " << i;
    }
  }
}

// Minimum time along a straight segment: the path limits are the tightest joint's, scaled by how much
// of the direction that joint carries; then a trapezoidal profile, or a triangular one if it is short.
double StraightLineMinimumTime(const std::vector<double>& from, const std::vector<double>& to,
                               const TimeParametrizationOptions& options) {
  const VectorXd delta = ToEigen(to) - ToEigen(from);
  const double length = delta.norm();
  double v = INFINITY;
  double a = INFINITY;
  for (Eigen::Index i = 0; i < delta.size(); ++i) {
    if (delta[i] == 0.0) continue;
    v = std::min(v, options.max_velocity[i] * length / std::abs(delta[i]));
    a = std::min(a, options.max_acceleration[i] * length / std::abs(delta[i]));
  }
  if (length >= v * v / a) return length / v + v / a;
  return 2.0 * std::sqrt(length / a);
}

TEST(ParametrizeTimeOptimalTest, RejectsBadInput) {
  const TimeParametrizationOptions good = Limits({1.0, 1.0}, {2.0, 2.0});
  const std::vector<std::vector<double>> path = {{0.0, 0.0}, {1.0, 1.0}};
  auto expect_invalid = [](const absl::StatusOr<Trajectory>& result, const char* text) {
    EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument) << text;
    EXPECT_THAT(std::string(result.status().message()), HasSubstr(text));
  };
  expect_invalid(ParametrizeTimeOptimal({}, good), "waypoints");
  expect_invalid(ParametrizeTimeOptimal({{0.0, 0.0}, {1.0}}, good), "waypoints[1]");
  expect_invalid(ParametrizeTimeOptimal({{0.0, NAN}}, good), "waypoints[0][1]");
  expect_invalid(ParametrizeTimeOptimal(path, Limits({1.0}, {2.0, 2.0})), "max_velocity");
  expect_invalid(ParametrizeTimeOptimal(path, Limits({1.0, 1.0}, {2.0, 2.0, 2.0})), "max_acceleration");
  expect_invalid(ParametrizeTimeOptimal(path, Limits({1.0, 0.0}, {2.0, 2.0})), "max_velocity[1] = 0");
  expect_invalid(ParametrizeTimeOptimal(path, Limits({1.0, 1.0}, {-2.0, 2.0})), "max_acceleration[0] = -2");
  expect_invalid(ParametrizeTimeOptimal(path, Limits({INFINITY, 1.0}, {2.0, 2.0})), "max_velocity[0] = inf");
  TimeParametrizationOptions options = good;
  options.max_deviation = -0.1;
  expect_invalid(ParametrizeTimeOptimal(path, options), "max_deviation = -0.1");
  options = good;
  options.sample_period_s = 0.0;
  expect_invalid(ParametrizeTimeOptimal(path, options), "sample_period_s = 0");
}

TEST(ParametrizeTimeOptimalTest, SingleOrRepeatedWaypointGivesZeroDuration) {
  const TimeParametrizationOptions options = Limits({1.0, 1.0}, {2.0, 2.0});
  for (const auto& waypoints : {std::vector<std::vector<double>>{{0.5, -0.5}},
                                std::vector<std::vector<double>>{{0.5, -0.5}, {0.5, -0.5}, {0.5, -0.5}}}) {
    const absl::StatusOr<Trajectory> trajectory = ParametrizeTimeOptimal(waypoints, options);
    ASSERT_TRUE(trajectory.ok()) << trajectory.status();
    EXPECT_EQ(trajectory->duration_s, 0.0);
    ASSERT_EQ(trajectory->samples.size(), 1u);
    EXPECT_EQ(trajectory->samples[0].positions, waypoints.front());
    EXPECT_EQ(trajectory->samples[0].velocities, std::vector<double>(2, 0.0));
  }
}

TEST(ParametrizeTimeOptimalTest, StraightSegmentMatchesTrapezoidalAndTriangularProfiles) {
  const TimeParametrizationOptions options = Limits({1.0, 2.0, 0.5}, {2.0, 1.0, 3.0});
  const std::vector<std::vector<std::vector<double>>> cases = {
      {{0.0, 0.0, 0.0}, {3.0, -1.0, 0.5}},   // long: trapezoidal
      {{0.0, 0.0, 0.0}, {0.05, 0.02, 0.0}},  // short: triangular
      {{1.0, 1.0, 1.0}, {1.0, 1.0, -1.0}},   // one joint moving
  };
  for (const auto& waypoints : cases) {
    const absl::StatusOr<Trajectory> trajectory = ParametrizeTimeOptimal(waypoints, options);
    ASSERT_TRUE(trajectory.ok()) << trajectory.status();
    ExpectValid(*trajectory, waypoints, options);
    const double expected = StraightLineMinimumTime(waypoints[0], waypoints[1], options);
    // Exact, not within a grid step: a line from rest to rest has its grid nodes at the switching points.
    EXPECT_NEAR(trajectory->duration_s, expected, 1e-9 * expected);
  }
}

TEST(ParametrizeTimeOptimalTest, CollinearAndRepeatedWaypointsDoNotSlowDown) {
  const TimeParametrizationOptions options = Limits({1.0, 1.0}, {2.0, 2.0});
  const absl::StatusOr<Trajectory> direct = ParametrizeTimeOptimal({{0.0, 0.0}, {2.0, 1.0}}, options);
  const std::vector<std::vector<double>> waypoints = {{0.0, 0.0}, {1.0, 0.5}, {1.0, 0.5}, {2.0, 1.0}};
  const absl::StatusOr<Trajectory> split = ParametrizeTimeOptimal(waypoints, options);
  ASSERT_TRUE(direct.ok() && split.ok());
  ExpectValid(*split, waypoints, options);
  EXPECT_NEAR(split->duration_s, direct->duration_s, 1e-3 * direct->duration_s);
}

TEST(ParametrizeTimeOptimalTest, ReversalStopsAtTheCorner) {
  const TimeParametrizationOptions options = Limits({1.0, 1.0}, {2.0, 2.0});
  const std::vector<std::vector<double>> waypoints = {{0.0, 0.0}, {1.0, 0.5}, {0.0, 0.0}};
  const absl::StatusOr<Trajectory> trajectory = ParametrizeTimeOptimal(waypoints, options);
  ASSERT_TRUE(trajectory.ok()) << trajectory.status();
  ExpectValid(*trajectory, waypoints, options);
  const double one_way = StraightLineMinimumTime(waypoints[0], waypoints[1], options);
  EXPECT_NEAR(trajectory->duration_s, 2.0 * one_way, 1e-9 * one_way);
}

TEST(ParametrizeTimeOptimalTest, CornerBlendKeepsWithinDeviationAndBeatsStopping) {
  TimeParametrizationOptions options = Limits({1.0, 1.0}, {2.0, 2.0});
  options.max_deviation = 0.05;
  const std::vector<std::vector<double>> waypoints = {{0.0, 0.0}, {1.0, 0.0}, {1.0, 1.0}};
  const absl::StatusOr<Trajectory> blended = ParametrizeTimeOptimal(waypoints, options);
  options.max_deviation = 0.0;
  const absl::StatusOr<Trajectory> stopping = ParametrizeTimeOptimal(waypoints, options);
  ASSERT_TRUE(blended.ok() && stopping.ok());
  options.max_deviation = 0.05;
  ExpectValid(*blended, waypoints, options);
  EXPECT_LT(blended->duration_s, stopping->duration_s);
  // Stopping at the corner: two rest-to-rest unit moves at v = 1, a = 2: 1.5 s each.
  EXPECT_NEAR(stopping->duration_s, 3.0, 0.03);
}

// Tiny blends have huge curvature and crawl; near-straight corners have huge radii. Both must stay exact.
TEST(ParametrizeTimeOptimalTest, ExtremeBlendsStayWithinLimits) {
  TimeParametrizationOptions options = Limits({1.0, 2.0, 1.5}, {2.0, 4.0, 3.0});
  options.max_deviation = 1e-6;
  const std::vector<std::vector<double>> sharp = {{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 0.1, 0.0}};
  const absl::StatusOr<Trajectory> tiny = ParametrizeTimeOptimal(sharp, options);
  ASSERT_TRUE(tiny.ok()) << tiny.status();
  ExpectValid(*tiny, sharp, options);
  options.max_deviation = 0.01;
  const std::vector<std::vector<double>> straight = {{0.0, 0.0, 0.0}, {1.0, 1e-9, 0.0}, {2.0, 0.0, 0.0}};
  const absl::StatusOr<Trajectory> nearly = ParametrizeTimeOptimal(straight, options);
  ASSERT_TRUE(nearly.ok()) << nearly.status();
  ExpectValid(*nearly, straight, options);
  const double direct = StraightLineMinimumTime(straight.front(), straight.back(), options);
  EXPECT_NEAR(nearly->duration_s, direct, 0.01 * direct);
}

TEST(ParametrizeTimeOptimalTest, RandomSevenJointPathsSucceedWithinLimits) {
  std::mt19937 rng(20260613);
  std::uniform_real_distribution<double> position(-3.0, 3.0);
  std::uniform_real_distribution<double> limit(0.5, 3.0);
  std::uniform_int_distribution<int> count(2, 10);
  std::uniform_real_distribution<double> deviation(0.001, 0.1);
  double slowest_s = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    TimeParametrizationOptions options;
    for (int i = 0; i < 7; ++i) {
      options.max_velocity.push_back(limit(rng));
      options.max_acceleration.push_back(2.0 * limit(rng));
    }
    options.max_deviation = deviation(rng);
    std::vector<std::vector<double>> waypoints(static_cast<std::size_t>(count(rng)));
    for (std::vector<double>& waypoint : waypoints) {
      for (int i = 0; i < 7; ++i) waypoint.push_back(position(rng));
    }
    const auto start = std::chrono::steady_clock::now();
    const absl::StatusOr<Trajectory> trajectory = ParametrizeTimeOptimal(waypoints, options);
    slowest_s =
        std::max(slowest_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    ASSERT_TRUE(trajectory.ok()) << "trial " << trial << ": " << trajectory.status();
    SCOPED_TRACE(::testing::Message() << "trial " << trial);
    ExpectValid(*trajectory, waypoints, options);
    if (::testing::Test::HasFailure()) break;  // one failing trial is enough to read
  }
  RecordProperty("slowest_call_ms", static_cast<int>(slowest_s * 1000.0));
  std::cout << "slowest call: " << slowest_s * 1000.0 << " ms\n";
}

}  // namespace
}  // namespace tandem::motion
