#include "core/robot/inverse_kinematics.h"

#include "core/common/enum_names.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "core/common/str_cat.h"

namespace tandem::robot {
namespace {

constexpr double kPi = std::numbers::pi;

// The numeric solver iterates until the error is this fraction of the tolerance, so that what it returns
// passes the final check with room to spare.
constexpr double kConvergenceMargin = 1e-3;

// Tip error as one 6-vector in the root frame: position difference, then rotation vector (angle * axis).
Eigen::Matrix<double, 6, 1> PoseError(const Eigen::Isometry3d& target, const Eigen::Isometry3d& reached) {
  const Eigen::AngleAxisd rotation(target.linear() * reached.linear().transpose());
  Eigen::Matrix<double, 6, 1> error;
  error << target.translation() - reached.translation(), rotation.angle() * rotation.axis();
  return error;
}

bool IsFinite(const Eigen::Isometry3d& pose) { return pose.matrix().allFinite(); }

// Largest joint difference, whole turns ignored on joints that turn.
double TurnDistance(std::span<const Joint> joints, std::span<const double> a, std::span<const double> b) {
  double distance = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double difference = a[i] - b[i];
    distance =
        std::max(distance, std::abs(joints[i].type == JointType::kPrismatic ? difference : WrapAngle(difference)));
  }
  return distance;
}

// Samples of [lower, upper], both included, at most `resolution` apart.
std::vector<double> Samples(const JointLimits& limits, double resolution) {
  const double range = limits.upper - limits.lower;
  const int intervals = std::max(1, static_cast<int>(std::ceil(range / resolution - 1e-9)));
  std::vector<double> samples;
  for (int i = 0; i <= intervals; ++i) samples.push_back(limits.lower + range * i / intervals);
  return samples;
}

// Why the analytic solver cannot serve `model`, or OK; on OK, `ur` holds it.
absl::Status FindAnalytic(const RobotModel& model, std::optional<UrIk>& ur) {
  absl::StatusOr<UrIk> found = UrIk::Create(model);
  if (!found.ok()) return found.status();
  const int ahead = found->geometry().first_joint;
  if (ahead > 1) {
    return absl::InvalidArgumentError(
        StrCat("the UR arm has ", ahead, " joints ahead of it; at most one (a track) can be sampled"));
  }
  if (ahead == 1 && model.joints()[0].type == JointType::kContinuous) {
    return absl::InvalidArgumentError(StrCat(
        "joint '", model.joints()[0].name, "' ahead of the UR arm is continuous; only a bounded joint can be sampled"));
  }
  ur = *std::move(found);
  return absl::OkStatus();
}

}  // namespace

std::string_view ToString(IkMethod method) {
  static constexpr std::array<std::string_view, 2> kNames = {"analytic", "numeric"};
  return EnumName(method, kNames);
}

InverseKinematics::InverseKinematics(const RobotModel& model)
    : kinematics_(model), analytic_status_(FindAnalytic(model, ur_)) {}

absl::Status InverseKinematics::ValidateOptions(const IkOptions& options) const {
  const auto invalid = [](std::string_view field, auto value, std::string_view what) {
    return absl::InvalidArgumentError(StrCat("options.", field, ": ", value, " ", what));
  };
  if (!options.seed.empty() && options.seed.size() != static_cast<size_t>(kinematics_.num_joints())) {
    return invalid("seed", options.seed.size(),
                   StrCat("values; give none or one per joint (", kinematics_.num_joints(), ")"));
  }
  for (size_t i = 0; i < options.seed.size(); ++i) {
    if (!std::isfinite(options.seed[i])) return invalid(StrCat("seed[", i, "]"), options.seed[i], "is not finite");
  }
  if (!(options.track_resolution > 0.0 && std::isfinite(options.track_resolution))) {
    return invalid("track_resolution", options.track_resolution, "must be > 0");
  }
  if (!(options.tolerance.position > 0.0)) {
    return invalid("tolerance.position", options.tolerance.position, "must be > 0");
  }
  if (!(options.tolerance.orientation > 0.0)) {
    return invalid("tolerance.orientation", options.tolerance.orientation, "must be > 0");
  }
  const NumericIkOptions& numeric = options.numeric;
  if (numeric.restarts < 0) return invalid("numeric.restarts", numeric.restarts, "must be >= 0");
  if (numeric.max_iterations < 1) return invalid("numeric.max_iterations", numeric.max_iterations, "must be >= 1");
  if (!(numeric.damping >= 0.0)) return invalid("numeric.damping", numeric.damping, "must be >= 0");
  if (!(numeric.max_step > 0.0)) return invalid("numeric.max_step", numeric.max_step, "must be > 0");
  if (!(numeric.distinct > 0.0)) return invalid("numeric.distinct", numeric.distinct, "must be > 0");
  return absl::OkStatus();
}

absl::StatusOr<IkResult> InverseKinematics::Solve(const Eigen::Isometry3d& tip_pose, const IkOptions& options) const {
  if (!IsFinite(tip_pose)) return absl::InvalidArgumentError("tip_pose: not finite");
  if (auto status = ValidateOptions(options); !status.ok()) return status;
  IkResult result = ur_.has_value() ? SolveAnalytic(tip_pose, options) : SolveNumeric(tip_pose, options);
  std::sort(result.solutions.begin(), result.solutions.end());
  return result;
}

IkResult InverseKinematics::SolveAnalytic(const Eigen::Isometry3d& tip_pose, const IkOptions& options) const {
  const int ahead = ur_->geometry().first_joint;
  UrIkOptions arm_options;
  arm_options.turn_copies = options.turn_copies;
  arm_options.tolerance = options.tolerance;
  if (!options.seed.empty()) {
    arm_options.seed.emplace();
    std::copy(options.seed.begin() + ahead, options.seed.end(), arm_options.seed->begin());
  }
  // With no joint ahead of the arm, one "sample" with the arm base at the root.
  const std::vector<double> samples =
      ahead == 0 ? std::vector<double>{0.0} : Samples(kinematics_.joints()[0].limits, options.track_resolution);

  IkResult result;
  result.method = IkMethod::kAnalytic;
  for (const double sample : samples) {
    const Eigen::Isometry3d arm_base = kinematics_.BodyPose(std::span(&sample, ahead), ahead);
    const UrIkResult arm = ur_->Solve(arm_base.inverse() * tip_pose, arm_options);
    for (const UrJointVector& q : arm.solutions) {
      std::vector<double> solution;
      solution.reserve(kinematics_.num_joints());
      if (ahead == 1) solution.push_back(sample);
      solution.insert(solution.end(), q.begin(), q.end());
      result.solutions.push_back(std::move(solution));
    }
    result.singular.wrist |= arm.singular.wrist;
    result.singular.shoulder |= arm.singular.shoulder;
    result.singular.elbow |= arm.singular.elbow;
  }
  return result;
}

IkResult InverseKinematics::SolveNumeric(const Eigen::Isometry3d& tip_pose, const IkOptions& options) const {
  const std::vector<Joint>& joints = kinematics_.joints();
  const int n = kinematics_.num_joints();
  std::mt19937 rng(options.numeric.random_seed);
  // Random starts cover the limits; a continuous joint one turn.
  const auto random_start = [&] {
    std::vector<double> q(n);
    for (int i = 0; i < n; ++i) {
      const JointLimits& limits = joints[i].limits;
      q[i] = joints[i].type == JointType::kContinuous
                 ? std::uniform_real_distribution<double>(-kPi, kPi)(rng)
                 : std::uniform_real_distribution<double>(limits.lower, limits.upper)(rng);
    }
    return q;
  };
  std::vector<double> first_start = options.seed;
  if (first_start.empty()) first_start.assign(n, 0.0);
  ClampToLimits(joints, first_start);

  std::vector<std::vector<double>> found;
  for (int start = 0; start <= options.numeric.restarts; ++start) {
    std::vector<double> q = start == 0 ? first_start : random_start();
    if (!Converge(tip_pose, options, q)) continue;
    for (int i = 0; i < n; ++i) {
      if (joints[i].type == JointType::kContinuous) q[i] = WrapAngle(q[i]);
    }
    if (std::none_of(found.begin(), found.end(), [&](const std::vector<double>& known) {
          return TurnDistance(joints, known, q) < options.numeric.distinct;
        })) {
      found.push_back(std::move(q));
    }
  }

  IkResult result;
  result.method = IkMethod::kNumeric;
  const std::vector<double> reference = options.seed.empty() ? std::vector<double>(n, 0.0) : options.seed;
  for (std::vector<double>& q : found) {
    if (options.turn_copies == TurnCopies::kAll) {
      AppendTurnCopies(std::span<const Joint>(joints), q, result.solutions);
    } else if (MoveToNearestTurnCopy(std::span<const Joint>(joints), reference, q)) {
      result.solutions.push_back(std::move(q));
    }
  }
  return result;
}

bool InverseKinematics::Converge(const Eigen::Isometry3d& tip_pose, const IkOptions& options,
                                 std::vector<double>& q) const {
  const NumericIkOptions& numeric = options.numeric;
  const IkTolerance& tolerance = options.tolerance;
  const int n = kinematics_.num_joints();
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(6, n);
  Eigen::Map<Eigen::VectorXd> positions(q.data(), n);
  for (int iteration = 0; iteration < numeric.max_iterations; ++iteration) {
    const Eigen::Matrix<double, 6, 1> error = PoseError(tip_pose, kinematics_.TipPose(q));
    if (error.head<3>().norm() <= kConvergenceMargin * tolerance.position &&
        error.tail<3>().norm() <= kConvergenceMargin * tolerance.orientation) {
      return true;
    }
    kinematics_.TipJacobian(q, jacobian);
    // Levenberg-Marquardt with the damping grown by the squared error (Sugihara 2011): large steps are
    // damped far from the target, Gauss-Newton's fast convergence is kept close to it.
    const double lambda = 0.5 * error.squaredNorm() + numeric.damping * numeric.damping;
    Eigen::MatrixXd normal = jacobian.transpose() * jacobian;
    normal.diagonal().array() += lambda;
    Eigen::VectorXd step = normal.ldlt().solve(jacobian.transpose() * error);
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > numeric.max_step) step *= numeric.max_step / largest;
    positions += step;
    ClampToLimits(kinematics_.joints(), q);
  }
  const Eigen::Matrix<double, 6, 1> error = PoseError(tip_pose, kinematics_.TipPose(q));
  return error.head<3>().norm() <= tolerance.position && error.tail<3>().norm() <= tolerance.orientation;
}

}  // namespace tandem::robot
