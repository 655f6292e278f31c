#include "core/motion/multi_goal_planner.h"

#include "core/common/enum_names.h"

#include "core/motion/joint_metric.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <string>
#include <string_view>
#include <utility>

#include <ompl/base/Goal.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "absl/status/status.h"
#include "core/collision/motion_validator.h"
#include "core/common/stopwatch.h"
#include "core/common/str_cat.h"
#include "core/robot/robot_model.h"

namespace tandem::motion {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Clock = std::chrono::steady_clock;

// The joint space seen by OMPL: joint limits as bounds, the track scaled by prismatic_weight.
struct JointSpace {
  JointMetric metric;
  std::vector<double> weights;  // state coordinate = q * weight
  std::vector<double> lower;    // real units
  std::vector<double> upper;

  JointSpace(const robot::RobotModel& robot, double prismatic_weight)
      : metric(robot.joints(), prismatic_weight), weights(metric.weights()) {
    for (const robot::Joint& joint : robot.joints()) {
      // Continuous joints have infinite limits, which a RealVectorStateSpace cannot sample.
      const bool continuous = joint.type == robot::JointType::kContinuous;
      lower.push_back(continuous ? -2 * std::numbers::pi : joint.limits.lower);
      upper.push_back(continuous ? 2 * std::numbers::pi : joint.limits.upper);
    }
  }
  int size() const { return static_cast<int>(weights.size()); }

  bool WithinLimits(std::span<const double> q) const {
    for (int i = 0; i < size(); ++i) {
      if (q[i] < lower[i] || q[i] > upper[i]) return false;
    }
    return true;
  }
  void ToState(std::span<const double> q, ob::State* state) const {
    double* values = state->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int i = 0; i < size(); ++i) values[i] = q[i] * weights[i];
  }
  void FromState(const ob::State* state, std::span<double> q) const {
    const double* values = state->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int i = 0; i < size(); ++i) q[i] = values[i] / weights[i];
  }
  // The weighted Euclidean distance, which is the state space's distance and the path length's metric.
  double Distance(std::span<const double> a, std::span<const double> b) const { return metric.Distance(a, b); }
};

// Validity of an OMPL state = the collision checker at the unscaled joint vector.
class CheckerValidity : public ob::StateValidityChecker {
 public:
  CheckerValidity(const ob::SpaceInformationPtr& si, const JointSpace& space, collision::CollisionChecker& checker)
      : ob::StateValidityChecker(si), space_(space), checker_(checker), q_(space.weights.size()) {}

  bool isValid(const ob::State* state) const override {
    space_.FromState(state, q_);
    return checker_.IsValid(q_);
  }

 private:
  const JointSpace& space_;
  collision::CollisionChecker& checker_;
  mutable std::vector<double> q_;  // OMPL's interface is const; the buffer saves an allocation per check
};

// OMPL motion validation by core/collision's MotionValidator, so that the planner, the shortcutting and the
// final re-check all use one definition of a valid segment (per-joint steps at the resolution, bisection).
class CollisionMotionValidator : public ob::MotionValidator {
 public:
  CollisionMotionValidator(const ob::SpaceInformationPtr& si, const JointSpace& space,
                           collision::CollisionChecker& checker, const collision::MotionValidatorOptions& options)
      : ob::MotionValidator(si), space_(space), validator_(checker, options),
        q0_(space.weights.size()), q1_(space.weights.size()) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    return Check(s1, s2).valid;
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    const collision::MotionCheck check = Check(s1, s2);
    if (check.valid) return true;
    // The last valid state is one step before the first invalid one.
    const double step = 1.0 / validator_.NumSteps(q0_, q1_);
    last_valid.second = std::max(0.0, check.first_invalid_fraction - step);
    if (last_valid.first != nullptr) si_->getStateSpace()->interpolate(s1, s2, last_valid.second, last_valid.first);
    return false;
  }

 private:
  collision::MotionCheck Check(const ob::State* s1, const ob::State* s2) const {
    space_.FromState(s1, q0_);
    space_.FromState(s2, q1_);
    const collision::MotionCheck check = validator_.Check(q0_, q1_);
    ++(check.valid ? valid_ : invalid_);
    return check;
  }

  const JointSpace& space_;
  mutable collision::MotionValidator validator_;  // holds the state being checked
  mutable std::vector<double> q0_, q1_;
};

// InformedRRT* whose samplers exist before solve(), so that every RNG of the call is created while the seed
// sequence is held (see the header); solve() keeps a sampler it finds allocated.
class SeededInformedRrtStar : public og::InformedRRTstar {
 public:
  using og::InformedRRTstar::InformedRRTstar;
  void AllocateSamplers() { allocSampler(); }
};

// RRT-Connect likewise: it allocates its sampler in solve() unless one is there.
class SeededRrtConnect : public og::RRTConnect {
 public:
  using og::RRTConnect::RRTConnect;
  void AllocateSamplers() { sampler_ = si_->allocStateSampler(); }
};

// A seeded planner (SeededInformedRrtStar, SeededRrtConnect) on `pdef`, set up with its samplers drawn
// now; the caller holds SeedMutex. `range`: its extension range, 0 for OMPL's default.
template <typename SeededPlanner>
std::shared_ptr<SeededPlanner> SetUp(const ob::SpaceInformationPtr& si, const ob::ProblemDefinitionPtr& pdef,
                                     double range) {
  auto planner = std::make_shared<SeededPlanner>(si);
  if (range > 0) planner->setRange(range);
  planner->setProblemDefinition(pdef);
  planner->setup();
  planner->AllocateSamplers();
  return planner;
}

// Serialises restarting OMPL's process-wide seed sequence and creating the RNGs that draw from it.
std::mutex& SeedMutex() {
  static std::mutex mutex;
  return mutex;
}

// What OMPL may print: its warnings and errors, not the lines every solve writes at its info level
// (several per movement, which flood a server's log and a benchmark's output), and not the error it logs,
// once any seed was drawn, on every restart of its seed sequence: RNGs created concurrently elsewhere would
// draw from the restarted sequence, but here every restart happens under SeedMutex. The rest goes on to the
// handler OMPL had. Installed once, before the first restart, so that no process-wide setting of OMPL (its
// handler, its log level) changes while another thread is inside solve().
class OmplLogFilter final : public ompl::msg::OutputHandler {
 public:
  explicit OmplLogFilter(ompl::msg::OutputHandler* next) : next_(next) {}
  void log(const std::string& text, ompl::msg::LogLevel level, const char* filename, int line) override {
    if (level < ompl::msg::LOG_WARN) return;
    if (level == ompl::msg::LOG_ERROR && text.rfind(kSeedRestartMessage, 0) == 0) return;
    if (next_ != nullptr) next_->log(text, level, filename, line);
  }

 private:
  static constexpr std::string_view kSeedRestartMessage = "Random number generation already started";
  ompl::msg::OutputHandler* next_;
};

// Restarts the seed sequence (OMPL ignores seed 0). The caller holds SeedMutex.
void RestartOmplSeeds(std::uint64_t seed) {
  static std::once_flag filter_installed;
  std::call_once(filter_installed, [] {
    static OmplLogFilter filter(ompl::msg::getOutputHandler());
    ompl::msg::useOutputHandler(&filter);
  });
  auto seed32 = static_cast<std::uint_fast32_t>((seed ^ (seed >> 32)) & 0xffffffffu);
  if (seed32 == 0) seed32 = 1;
  ompl::RNG::setSeed(seed32);
}

absl::Status CheckInputs(int num_joints, std::span<const double> start,
                         const std::vector<std::vector<double>>& goals, const MovementPlanningOptions& options) {
  const auto check_vector = [&](std::span<const double> q, const std::string& name) -> absl::Status {
    if (static_cast<int>(q.size()) != num_joints) {
      return absl::InvalidArgumentError(StrCat(name, " has ", q.size(), " positions, the robot ", num_joints, " joints"));
    }
    for (size_t i = 0; i < q.size(); ++i) {
      if (!std::isfinite(q[i])) return absl::InvalidArgumentError(StrCat(name, "[", i, "] is ", q[i]));
    }
    return absl::OkStatus();
  };
  if (absl::Status status = check_vector(start, "start"); !status.ok()) return status;
  if (goals.empty()) return absl::InvalidArgumentError("the goal set is empty");
  for (size_t g = 0; g < goals.size(); ++g) {
    if (absl::Status status = check_vector(goals[g], StrCat("goals[", g, "]")); !status.ok()) return status;
  }
  const auto bad = [](const char* name, double value) {
    return absl::InvalidArgumentError(StrCat("options.", name, " is out of range: ", value));
  };
  if (!(options.convergence_fraction >= 0 && options.convergence_fraction < 1)) {
    return bad("convergence_fraction", options.convergence_fraction);
  }
  if (options.convergence_iterations <= 0) return bad("convergence_iterations", options.convergence_iterations);
  if (options.max_goals <= 0) return bad("max_goals", options.max_goals);
  if (options.cost_bound && !(*options.cost_bound > 0)) return bad("cost_bound", *options.cost_bound);
  if (options.seed == 0) return bad("seed", 0);
  if (!(options.range >= 0) || !std::isfinite(options.range)) return bad("range", options.range);
  if (!(options.search_margin > 0)) return bad("search_margin", options.search_margin);
  if (!(options.resolution > 0) || !std::isfinite(options.resolution)) return bad("resolution", options.resolution);
  if (!(options.prismatic_weight > 0) || !std::isfinite(options.prismatic_weight)) {
    return bad("prismatic_weight", options.prismatic_weight);
  }
  return absl::OkStatus();
}

// A goal kept for planning, with the straight-line lower bound of any path to it.
struct KeptGoal {
  int index;
  double lower_bound;
};

// The valid goals within the limits whose lower bound beats options.cost_bound, the max_goals nearest,
// nearest first.
std::vector<KeptGoal> SelectGoals(const JointSpace& space, collision::CollisionChecker& checker,
                                  std::span<const double> start, const std::vector<std::vector<double>>& goals,
                                  const MovementPlanningOptions& options) {
  std::vector<KeptGoal> kept;
  for (int g = 0; g < static_cast<int>(goals.size()); ++g) {
    const double bound = space.Distance(start, goals[g]);
    if (options.cost_bound && bound >= *options.cost_bound) continue;
    kept.push_back({g, bound});
  }
  // Nearest first, so that the collision checks stop once max_goals valid goals are found.
  std::stable_sort(kept.begin(), kept.end(),
                   [](const KeptGoal& a, const KeptGoal& b) { return a.lower_bound < b.lower_bound; });
  std::vector<KeptGoal> valid;
  for (const KeptGoal& goal : kept) {
    if (static_cast<int>(valid.size()) == options.max_goals) break;
    if (space.WithinLimits(goals[goal.index]) && checker.IsValid(goals[goal.index])) valid.push_back(goal);
  }
  return valid;
}

// Weighted joint-space length of a polyline, rad.
double PathCost(const JointSpace& space, const std::vector<std::vector<double>>& waypoints) {
  double cost = 0.0;
  for (size_t i = 1; i < waypoints.size(); ++i) cost += space.Distance(waypoints[i - 1], waypoints[i]);
  return cost;
}

// The path's states in real units, with the exact start and goal vectors at its ends (the unscaling of the
// track may differ from them in the last bit).
std::vector<std::vector<double>> ToWaypoints(const JointSpace& space, const og::PathGeometric& path,
                                             std::span<const double> start, const std::vector<double>& goal) {
  std::vector<std::vector<double>> waypoints;
  for (unsigned i = 0; i < path.getStateCount(); ++i) {
    std::vector<double> q(space.weights.size());
    space.FromState(path.getState(i), q);
    waypoints.push_back(std::move(q));
  }
  waypoints.front().assign(start.begin(), start.end());
  waypoints.back() = goal;
  return waypoints;
}

// True when every segment passes an independent collision::MotionValidator and every waypoint is within
// the limits: shortcutting must not be trusted blindly, since it interpolates new states.
bool AllSegmentsValid(const JointSpace& space, collision::CollisionChecker& checker,
                      const collision::MotionValidatorOptions& options,
                      const std::vector<std::vector<double>>& waypoints) {
  collision::MotionValidator validator(checker, options);
  for (size_t i = 0; i < waypoints.size(); ++i) {
    if (!space.WithinLimits(waypoints[i])) return false;
    if (i > 0 && !validator.Check(waypoints[i - 1], waypoints[i]).valid) return false;
  }
  return true;
}

// The kept goal nearest to the path's last state (the one GoalStates was satisfied by).
int ReachedGoal(const JointSpace& space, const std::vector<KeptGoal>& kept,
                const std::vector<std::vector<double>>& goals, std::span<const double> end) {
  int best = kept.front().index;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const KeptGoal& goal : kept) {
    const double distance = space.Distance(end, goals[goal.index]);
    if (distance < best_distance) best_distance = distance, best = goal.index;
  }
  return best;
}

// Stops when the best cost improved by less than `fraction` over the last `window` iterations.
class CostConvergence {
 public:
  CostConvergence(const og::RRTstar& planner, double fraction, int window)
      : planner_(planner), fraction_(fraction), window_(static_cast<unsigned>(window)) {}

  bool operator()() {
    const double cost = planner_.bestCost().value();
    if (!std::isfinite(cost)) return false;
    const unsigned iteration = planner_.numIterations();
    if (cost < reference_cost_ * (1.0 - fraction_)) {
      reference_cost_ = cost;
      reference_iteration_ = iteration;
      return false;
    }
    return iteration - reference_iteration_ >= window_;
  }

 private:
  const og::RRTstar& planner_;
  double fraction_;
  unsigned window_;
  double reference_cost_ = std::numeric_limits<double>::infinity();
  unsigned reference_iteration_ = 0;
};

// One search (InformedRRT* or RRT-Connect, options.search) from `start` to the goals `searched` (a subset
// of the kept goals, sorted by bound), in the box spanned by them and the start. The shortcut path when one
// was found.
struct Search {
  MovementStatus status = MovementStatus::kNoSolution;
  std::vector<std::vector<double>> waypoints;
  int goal_index = -1;
  double cost = std::numeric_limits<double>::infinity();
  int iterations = 0;
};

// The space a search samples: the box spanned by the start and the goals `searched`, widened by the
// search margin and kept within the joint limits, with the checker's validity and motion checks.
std::shared_ptr<ob::SpaceInformation> SearchSpace(const JointSpace& space, collision::CollisionChecker& checker,
                                                  std::span<const double> start,
                                                  const std::vector<std::vector<double>>& goals,
                                                  const std::vector<KeptGoal>& searched,
                                                  const MovementPlanningOptions& options,
                                                  const collision::MotionValidatorOptions& validator_options) {
  auto state_space = std::make_shared<ob::RealVectorStateSpace>(space.size());
  ob::RealVectorBounds bounds(space.size());
  for (int i = 0; i < space.size(); ++i) {
    double low = start[i], high = start[i];
    for (const KeptGoal& goal : searched) {
      low = std::min(low, goals[goal.index][i]);
      high = std::max(high, goals[goal.index][i]);
    }
    const double margin = options.search_margin / space.weights[i];
    bounds.setLow(i, std::max(space.lower[i], low - margin) * space.weights[i]);
    bounds.setHigh(i, std::min(space.upper[i], high + margin) * space.weights[i]);
  }
  state_space->setBounds(bounds);
  auto si = std::make_shared<ob::SpaceInformation>(state_space);
  si->setStateValidityChecker(std::make_shared<CheckerValidity>(si, space, checker));
  si->setMotionValidator(std::make_shared<CollisionMotionValidator>(si, space, checker, validator_options));

  return si;
}

// From `start` to any of the goals `searched`, by the shortest path.
std::shared_ptr<ob::ProblemDefinition> SearchProblem(const std::shared_ptr<ob::SpaceInformation>& si,
                                                     const JointSpace& space, std::span<const double> start,
                                                     const std::vector<std::vector<double>>& goals,
                                                     const std::vector<KeptGoal>& searched,
                                                     const MovementPlanningOptions& options) {
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> state(si->getStateSpace());
  space.ToState(start, state.get());
  pdef->addStartState(state);
  auto goal_states = std::make_shared<ob::GoalStates>(si);
  for (const KeptGoal& goal : searched) {
    space.ToState(goals[goal.index], state.get());
    goal_states->addState(state);
  }
  pdef->setGoal(goal_states);
  auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
  // No path to the nearest goal is shorter than its straight line, so within the fraction of it no path
  // can improve by more than the fraction: stop there instead of running to the budget.
  objective->setCostThreshold(ob::Cost(searched.front().lower_bound * (1.0 + options.convergence_fraction)));
  pdef->setOptimizationObjective(objective);

  return pdef;
}

// The solution `pdef` holds, shortcut when that stays collision-free, into `search`; a path that fails the
// final check leaves it kNoSolution.
void TakeSolution(const JointSpace& space, collision::CollisionChecker& checker, std::span<const double> start,
                  const std::vector<std::vector<double>>& goals, const std::vector<KeptGoal>& searched,
                  const MovementPlanningOptions& options, const collision::MotionValidatorOptions& validator_options,
                  const ob::ProblemDefinition& pdef, og::PathSimplifier& simplifier, Search& search) {
  og::PathGeometric path(*pdef.getSolutionPath()->as<og::PathGeometric>());
  std::vector<double> end(space.weights.size());
  space.FromState(path.getStates().back(), end);
  const int reached = ReachedGoal(space, searched, goals, end);
  std::vector<std::vector<double>> raw = ToWaypoints(space, path, start, goals[reached]);
  if (options.simplify) {
    simplifier.reduceVertices(path);
    simplifier.shortcutPath(path);
    std::vector<std::vector<double>> simplified = ToWaypoints(space, path, start, goals[reached]);
    if (AllSegmentsValid(space, checker, validator_options, simplified)) raw = std::move(simplified);
  }
  if (!AllSegmentsValid(space, checker, validator_options, raw)) return;
  search.status = MovementStatus::kExactSolution;
  search.goal_index = reached;
  search.cost = PathCost(space, raw);
  search.waypoints = std::move(raw);
}

Search SearchGoals(const JointSpace& space, collision::CollisionChecker& checker, std::span<const double> start,
                   const std::vector<std::vector<double>>& goals, const std::vector<KeptGoal>& searched,
                   const MovementPlanningOptions& options, const collision::MotionValidatorOptions& validator_options,
                   const Termination& termination, std::int64_t iterations_before) {
  Search search;
  const auto si = SearchSpace(space, checker, start, goals, searched, options, validator_options);
  const auto pdef = SearchProblem(si, space, start, goals, searched, options);
  std::shared_ptr<ob::Planner> planner;
  std::shared_ptr<SeededInformedRrtStar> rrt_star;  // the planner, when it is the optimizing one
  std::unique_ptr<og::PathSimplifier> simplifier;
  {
    const std::lock_guard<std::mutex> lock(SeedMutex());
    RestartOmplSeeds(options.seed);
    si->setup();
    if (options.search == SearchKind::kOptimizing) {
      planner = rrt_star = SetUp<SeededInformedRrtStar>(si, pdef, options.range);
    } else {
      planner = SetUp<SeededRrtConnect>(si, pdef, options.range);
    }
    simplifier = std::make_unique<og::PathSimplifier>(si);
  }

  bool timed_out = false;
  bool cancelled = false;
  // RRT-Connect counts no iterations: it polls the termination once per extension, which counts as one.
  std::int64_t polls = 0;
  const auto iterations = [&]() -> std::int64_t {
    return rrt_star ? static_cast<std::int64_t>(rrt_star->numIterations()) : polls;
  };
  std::optional<CostConvergence> converged;
  if (rrt_star) converged.emplace(*rrt_star, options.convergence_fraction, options.convergence_iterations);
  const ob::PlannerTerminationCondition ptc = ob::plannerOrTerminationCondition(
      ob::plannerOrTerminationCondition(
          ob::PlannerTerminationCondition([&] {
            ++polls;
            return timed_out = timed_out || termination.Expired() || termination.ReachedCap(iterations_before + iterations());
          }),
          ob::PlannerTerminationCondition([&] { return cancelled = cancelled || termination.Cancelled(); })),
      ob::PlannerTerminationCondition([&] { return converged && (*converged)(); }));
  const ob::PlannerStatus solved = planner->solve(ptc);
  search.iterations = static_cast<int>(iterations());
  if (cancelled) {
    search.status = MovementStatus::kCancelled;
    return search;
  }
  if (solved != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution()) {
    search.status = timed_out ? MovementStatus::kTimeout : MovementStatus::kNoSolution;
    return search;
  }

  TakeSolution(space, checker, start, goals, searched, options, validator_options, *pdef, *simplifier, search);
  return search;
}

// Half of the time and of the iterations `termination` leaves after `iterations_so_far`.
Termination HalfOfWhatIsLeft(const Termination& termination, std::int64_t iterations_so_far) {
  Termination half = termination;
  if (termination.deadline != Termination::Clock::time_point::max()) {
    const Termination::Clock::time_point now = Termination::Clock::now();
    half.deadline = now + (termination.deadline - now) / 2;
  }
  if (termination.max_iterations != std::numeric_limits<std::int64_t>::max()) {
    half.max_iterations = iterations_so_far + (termination.max_iterations - iterations_so_far) / 2;
  }
  return half;
}

// The first goal, in bound order, that a free straight segment from `start` reaches; or that the search
// was cancelled while it looked, so that nothing more is set up.
struct DirectGoal {
  std::optional<KeptGoal> goal;
  bool cancelled = false;
};
DirectGoal FirstDirectGoal(collision::CollisionChecker& checker,
                           const collision::MotionValidatorOptions& validator_options, std::span<const double> start,
                           const std::vector<std::vector<double>>& goals, const std::vector<KeptGoal>& kept,
                           const Termination& termination) {
  collision::MotionValidator direct(checker, validator_options);
  for (const KeptGoal& goal : kept) {
    if (termination.Cancelled()) return {.goal = std::nullopt, .cancelled = true};
    if (termination.Expired()) break;
    if (direct.Check(start, goals[goal.index]).valid) return {.goal = goal};
  }
  return {};
}

// The search in two bands of the bound (see PlanToGoalSet), from `best`, the best path so far (the direct
// one, or none). Returns the status of the last search made; kCancelled ends them.
MovementStatus SearchBands(const JointSpace& space, collision::CollisionChecker& checker, std::span<const double> start,
                           const std::vector<std::vector<double>>& goals, const std::vector<KeptGoal>& searched,
                           const MovementPlanningOptions& options,
                           const collision::MotionValidatorOptions& validator_options, const Termination& termination,
                           std::optional<Search>& best, MovementResult& result) {
  MovementStatus last_status = MovementStatus::kNoSolution;
  std::vector<KeptGoal> near = {searched.front()};
  std::vector<KeptGoal> far(searched.begin() + 1, searched.end());
  for (std::vector<KeptGoal>* band : {&near, &far}) {
    if (best) {
      const double beat = best->cost * (1.0 - options.convergence_fraction);
      std::erase_if(*band, [&](const KeptGoal& g) { return g.lower_bound >= beat; });
    }
    if (band->empty()) continue;
    if (termination.Expired() || termination.ReachedCap(result.iterations)) {
      if (!best) last_status = MovementStatus::kTimeout;
      result.cut_short = true;
      continue;
    }
    // With a convergence stop the nearest goal's search ends when it has converged and leaves the rest of
    // the budget to the other goals. Without one (a reference run that spends its whole budget improving)
    // it would leave them nothing: it gets half the time and the iterations left.
    const Termination band_termination = band == &near && !far.empty() && !(options.convergence_fraction > 0.0)
                                             ? HalfOfWhatIsLeft(termination, result.iterations)
                                             : termination;
    Search found = SearchGoals(space, checker, start, goals, *band, options, validator_options, band_termination,
                               result.iterations);
    result.iterations += found.iterations;
    if (found.status == MovementStatus::kCancelled) return MovementStatus::kCancelled;
    if (found.status == MovementStatus::kTimeout) result.cut_short = true;
    last_status = found.status;
    if (found.status == MovementStatus::kExactSolution && (!best || found.cost < best->cost)) best = std::move(found);
  }
  return last_status;
}

}  // namespace

std::string_view ToString(MovementStatus status) {
  static constexpr std::array<std::string_view, 6> kNames = {"ExactSolution", "NoSolution", "Timeout",
                                                             "Cancelled",     "InvalidStart", "NoValidGoal"};
  return EnumName(status, kNames);
}

absl::StatusOr<MovementResult> PlanToGoalSet(collision::CollisionChecker& checker, std::span<const double> start,
                                             const std::vector<std::vector<double>>& goals,
                                             const MovementPlanningOptions& options, const Termination& termination) {
  const Clock::time_point began = Clock::now();
  const robot::RobotModel& robot = checker.world().robot();
  if (absl::Status status = CheckInputs(robot.num_joints(), start, goals, options); !status.ok()) return status;

  MovementResult result;
  const auto finish = [&](MovementStatus status) {
    result.status = status;
    result.planning_time_s = SecondsSince(began);
    return result;
  };
  const JointSpace space(robot, options.prismatic_weight);
  if (!space.WithinLimits(start) || !checker.IsValid(start)) return finish(MovementStatus::kInvalidStart);
  const std::vector<KeptGoal> kept = SelectGoals(space, checker, start, goals, options);
  result.goals_considered = static_cast<int>(kept.size());
  if (kept.empty()) return finish(MovementStatus::kNoValidGoal);
  if (kept.front().lower_bound == 0.0) {  // already there: OMPL would need a sample to notice
    result.waypoints = {std::vector<double>(start.begin(), start.end()), goals[kept.front().index]};
    result.goal_index = kept.front().index;
    return finish(MovementStatus::kExactSolution);
  }
  const collision::MotionValidatorOptions validator_options{.resolution = options.resolution,
                                                            .prismatic_weight = options.prismatic_weight};
  // A free straight segment to a goal costs exactly that goal's lower bound. For the first goal in bound
  // order that is optimal: no path to any goal is shorter. For a later one it is only an upper bound: a
  // detour to a nearer goal whose own segment is blocked may still be shorter, so RRT* then searches the
  // goals whose bound can beat it and the direct path stands unless it finds better. This settles the
  // short approach and retreat moves at once, which RRT* would only find by sampling a narrow passage (the
  // fingers between neighbouring cubes).
  const DirectGoal direct = FirstDirectGoal(checker, validator_options, start, goals, kept, termination);
  if (direct.cancelled) return finish(MovementStatus::kCancelled);
  const std::optional<KeptGoal>& direct_goal = direct.goal;
  const auto direct_result = [&] {
    result.waypoints = {std::vector<double>(start.begin(), start.end()), goals[direct_goal->index]};
    result.goal_index = direct_goal->index;
    result.cost = direct_goal->lower_bound;
    return finish(MovementStatus::kExactSolution);
  };
  std::vector<KeptGoal> searched = kept;
  if (direct_goal) {
    // Only a goal whose bound beats the direct path by more than the convergence fraction is worth a search.
    std::erase_if(searched, [&](const KeptGoal& g) {
      return g.lower_bound >= direct_goal->lower_bound * (1.0 - options.convergence_fraction);
    });
    if (searched.empty()) return direct_result();
  }

  // The search runs in two bands of the bound: first the nearest goal alone, in a box around it that stays
  // small and so is sampled densely, exactly the search a single-goal planner runs, with the same budget;
  // then, with the time left, every goal whose bound can still beat the best path found, at once. The
  // result is never worse than the nearest goal's own search with the same seed; a caller may plan again
  // without that goal when it has no path in time, as a single-goal planner tries the next one. One
  // search over many goals spreads its samples over the span of all of them, and before its first solution
  // (when informed sampling starts) it can miss a detour to the nearest goal that the small box finds:
  // multi-goal did worse than single-goal in the cluttered cell while its first band held every goal
  // within search_margin of the nearest.
  std::optional<Search> best;
  if (direct_goal) {
    best = Search{MovementStatus::kExactSolution, {}, direct_goal->index, direct_goal->lower_bound, 0};
  }
  const MovementStatus last_status =
      SearchBands(space, checker, start, goals, searched, options, validator_options, termination, best, result);
  if (last_status == MovementStatus::kCancelled) return finish(MovementStatus::kCancelled);
  if (!best) return finish(last_status);
  if (best->waypoints.empty()) return direct_result();
  result.waypoints = std::move(best->waypoints);
  result.goal_index = best->goal_index;
  result.cost = best->cost;
  return finish(MovementStatus::kExactSolution);
}

}  // namespace tandem::motion
