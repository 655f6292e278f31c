#pragma once
// Computes a robot's allowed-collision matrix by sampling, as MoveIt's setup assistant does: pose the robot
// at many random configurations within its joint limits and count, for every pair of bodies and every
// (body, fixture) pair, how often they overlap. Then:
//   - adjacent bodies (joined by one joint) are allowed: they meet at the joint by construction;
//   - body pairs in contact in every sample are allowed ("always"): they can never be apart, so checking
//     them would reject every configuration;
//   - body pairs in contact in no sample are allowed ("never"): checking them would only cost time. This is
//     a statistical claim; a rare posture the samples missed is not checked, so sample generously and
//     review the result;
//   - (body, fixture) pairs in contact in no sample are allowed ("never"), such as the carriage beside the
//     table. This matters beyond speed: distance queries skip allowed pairs, and a constant
//     carriage-to-table gap would otherwise mask the arm's clearance. The matrix is therefore one of the
//     robot in its cell: compute it again when a fixture moves;
//   - a (body, fixture) pair in contact in every sample is allowed ("always") only when that contact holds
//     by construction: a body the track alone carries (no revolute or continuous joint between it and the
//     root: the carriage, with base_link welded to it) against the fixture it rides in, which the options
//     name (AcmSamplingOptions::track_fixture). Any other fixture that overlaps a body in every sample
//     (a table grown around the robot, or moved onto the rail) is a collision and stays checked.
// Fixtures are the scene's obstacles, placed as in the cell; objects (cubes) are ignored.

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "core/common/termination.h"
#include "core/collision/allowed_collision_matrix.h"
#include "core/model/scene.h"
#include "core/robot/robot_model.h"

namespace tandem::collision {

// The samples a cell's ACM is drawn from wherever a world of the cell is built (the server's collision worlds,
// the simulated cell's separation monitor), so that both allow the same pairs.
inline constexpr int kCellAcmSamples = 2000;

struct AcmSamplingOptions {
  int num_samples = 5000;  // random configurations, uniform within the joint limits
  std::uint64_t seed = 1;  // the same seed gives the same matrix
  // The id of the fixture the track-carried bodies ride in (the rail the URDF's track joint runs on): the
  // one fixture whose contact with them in every sample is allowed. It is configuration, not inferred from
  // the scene, so that no fixture's shape or position can earn the allowance.
  std::string track_fixture = "track";
};

// The ACM of `robot` placed in `cell` (its robot_base and obstacles), by sampling. Continuous joints are
// sampled in [-pi, pi]. Errors: INVALID_ARGUMENT for num_samples < 1, an invalid robot_base pose or
// obstacle (naming the field); CANCELLED or DEADLINE_EXCEEDED when `termination` stops it (looked at every
// 64 samples: a few milliseconds).
absl::StatusOr<AllowedCollisionMatrix> ComputeAllowedCollisionMatrix(const robot::RobotModel& robot,
                                                                     const model::Scene& cell,
                                                                     const AcmSamplingOptions& options = {},
                                                                     const Termination& termination = {});

}  // namespace tandem::collision
