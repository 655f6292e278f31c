// action_planning: the paper's Experiment 2 on our cell, in three cells: the open one (mosaic-50), the
// cluttered one (mosaic-50-cluttered: posts and a low bar between the supply and the mosaic) and the
// two-sided one (mosaic-50-two-sided: the robot's cubes in bins behind its track and at both ends). The robot's
// 25 pick-and-place tasks of one fixed feasible task plan of the 50-cube mosaic, executed in the plan's
// order, each planned online against the scene as it is by then, with the human present.
//
// Protocol:
// - The task plan: FEASIBLE (a random feasible plan) of the mosaic-50 model as the server builds it, the
//   first seed from 1 up whose plan gives the robot 25 tasks (as in the paper); its robot tasks in order of
//   expected start.
// - The scene evolves: before each robot task, the human tasks that end by its expected start are done (the
//   human takes the free cube of the colour nearest to it); after it, the robot's cube sits in its slot.
// - The human: the capsule mannequin (core/action/human_posture) at the scene's human pose, reaching with
//   the arm on that side toward the slot of the human task running when the robot task starts (else the
//   next one to start).
// - Each robot task starts where the previous one ended (home for the first).
// - Strategies: multi_goal, single_goal (the paper's: the cube nearest the tool), precomputed, lookahead and
//   joint_nearest_goal (the goal nearest in joint space over all cubes), each `runs` runs with seeds 1..runs and
//   the server's settings (1 s budget per movement, goals at the nearest turn copy, the 1 cm safety
//   margin). A task a strategy fails (after waiting for the human) counts as failed and is planned again
//   with 10 s per movement, as an executive would retry it; its distance counts, so that every sum covers
//   the same tasks. precomputed first runs its offline phase (core/action/offline_paths.h) on the scene as set up,
//   for the colours the plan gives the robot, timed and reported, then replays it blind in every run.
// - reference: one run, multi-goal with 10 s per movement and no convergence stop (2 s with --quick), as the
//   best cost reachable.
// - paired: in the first multi-goal runs, each task is also planned single-goal and look-ahead from the
//   very same state (not executed), so that costs compare on identical problems.
// - goal_set_size: the first robot tasks planned multi-goal with the planner keeping only the N goals
//   nearest by straight-line bound per movement (N = 1 is the single-goal choice).
// Distances are joint-space path lengths (rad, a metre of track counted as a radian); motion times are the
// time-parametrized trajectories plus gripper times, execution times those plus the planning of every
// action, during which the robot waits (as the paper's Experiment 2 counts it; the reference's is its motion
// time); planning time per action includes goal generation.
//
// Usage: action_planning_bench --data DIR --out FILE.json --markdown FILE.md [--quick]
// TANDEM_BENCH_DEBUG=1 also prints every plan's movements and the contacts behind a failed start;
// TANDEM_BENCH_CELL=open|cluttered|two_sided runs one cell alone.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bench/driver_util.h"
#include "core/action/action_planner.h"
#include "core/action/offline_paths.h"
#include "core/common/str_cat.h"
#include "core/action/human_posture.h"
#include "core/collision/allowed_collision_sampling.h"
#include "core/collision/collision_checker.h"
#include "core/collision/collision_world.h"
#include "core/model/eigen_pose.h"
#include "core/process/mosaic_model.h"
#include "core/process/process_planner.h"
#include "core/process/robot_durations.h"
#include "core/robot/inverse_kinematics.h"

namespace {

using namespace tandem;

constexpr int kRobotTasks = 25;
// Per movement, for a task a strategy failed: the reference's budget.
constexpr double kRetryBudgetS = 10.0;

// The paper's Experiment 2 (Table II): 25 robot tasks on its cell.
struct PaperRow {
  double distance_rad;
  double exec_time_s;
  double planning_s_per_action;  // < 0: not reported
};
const std::map<std::string, PaperRow> kPaper = {{"precomputed", {1487, 632, -1}},
                                                {"single_goal", {1480, 629, 0.567}},
                                                {"multi_goal", {768, 500, 2.65}}};

using bench::Mean;
using bench::Median;
using bench::Number;
using bench::Stdev;

struct TaskRef {
  std::string slot;
  std::string colour;
  double start_s = 0.0;
  double end_s = 0.0;
};

// The cell: robot, IK, the allowed-collision matrix (computed once; it depends on the fixtures only).
struct Cell {
  robot::RobotModel robot;
  std::shared_ptr<const robot::InverseKinematics> ik;
  collision::AllowedCollisionMatrix acm;
  model::Scene initial;
};

const model::Slot& SlotOf(const model::Scene& scene, const std::string& label) {
  if (const model::Slot* slot = model::FindSlot(scene, label)) return *slot;
  throw std::runtime_error("no slot " + label);
}

void Place(model::Scene& scene, const std::string& object_id, const std::string& slot_label) {
  if (!model::PlaceObjectInSlot(scene, object_id, slot_label)) {
    throw std::runtime_error("cannot place " + object_id + " into " + slot_label);
  }
}

// The human's move: the free cube of the colour nearest to the human into the slot.
void HumanDoes(model::Scene& scene, const TaskRef& task) {
  const Eigen::Vector3d human = model::ToIsometry(scene.human.pose).translation();
  const model::Object* nearest = nullptr;
  double best = 1e9;
  for (const auto& object : scene.objects) {
    if (object.state != model::ObjectState::kFree || object.tags.at("color") != task.colour) continue;
    const double d = (model::ToIsometry(object.pose).translation() - human).norm();
    if (d < best) {
      best = d;
      nearest = &object;
    }
  }
  if (nearest == nullptr) throw std::runtime_error("no free " + task.colour + " cube for the human");
  Place(scene, nearest->id, task.slot);
}

action::ActionModel Action() {
  action::PickAndPlaceOptions o;
  if (const char* offset = std::getenv("TANDEM_BENCH_OFFSET")) o.approach_offset_m = std::atof(offset);
  return action::PickAndPlace(o);
}

struct Setting {
  std::string name;
  action::ActionStrategy strategy = action::ActionStrategy::kMultiGoal;
  double budget_s = 1.0;
  bool converge = true;
  int max_goals = 100;
};

action::ActionPlanningOptions OptionsOf(const Setting& setting, std::uint64_t seed) {
  action::ActionPlanningOptions options;
  options.strategy = setting.strategy;
  options.movement_budget_s = setting.budget_s;
  options.movement.seed = seed;
  options.movement.max_goals = setting.max_goals;
  if (!setting.converge) options.movement.convergence_fraction = 0.0;
  options.goals.turn_copies = robot::TurnCopies::kNearest;  // as the server plans
  return options;
}

struct TaskResult {
  bool ok = false;
  std::string error;
  double cost_rad = 0.0;
  double duration_s = 0.0;
  double planning_s = 0.0;
  std::map<std::string, int> sources;
  int moves = 0;
  int straight_moves = 0;  // paths that are one straight joint-space segment
  action::ActionProfile profile;
};

TaskResult ResultOf(const absl::StatusOr<action::ActionPlan>& plan) {
  TaskResult result;
  if (!plan.ok()) {
    result.error = std::string(plan.status().message());
    return result;
  }
  result.ok = true;
  result.cost_rad = plan->cost_rad;
  result.duration_s = plan->duration_s;
  result.planning_s = plan->planning_time_s;
  result.profile = plan->profile;
  for (const auto& m : plan->movements) {
    if (m.trajectory.samples.empty()) continue;
    ++result.sources[std::string(action::ToString(m.source))];
    ++result.moves;
    if (m.waypoints == 2) ++result.straight_moves;
  }
  return result;
}

struct Paired {
  std::vector<double> multi, single, lookahead;  // per task, from identical states
};

struct RunResult {
  std::vector<TaskResult> tasks;
  double distance_rad = 0.0;
  double motion_time_s = 0.0;  // the trajectories and the gripper
  // motion_time_s plus the planning of every action: the robot waits while it plans online (the paper's
  // Experiment 2 counts it); an offline phase is not counted, a replayed path costs nothing.
  double exec_time_s = 0.0;
  int failures = 0;   // tasks not planned within the strategy's budget
  int unplanned = 0;  // of those, tasks not planned with kRetryBudgetS either; left out of the sums
  int waits = 0;  // tasks planned again once the human's reaching arm was out of the way
};

// One execution of the robot's tasks in order. `paired` (optional) also plans single-goal and look-ahead
// from each state, not executed.
RunResult Execute(const Cell& cell, const std::vector<TaskRef>& robot_tasks, const std::vector<TaskRef>& human_tasks,
                  const Setting& setting, std::uint64_t seed, action::PathCache* cache, Paired* paired,
                  size_t task_limit = kRobotTasks) {
  model::Scene scene = cell.initial;
  std::vector<double> q = scene.robot.positions;
  std::vector<bool> human_done(human_tasks.size(), false);
  RunResult run;
  for (size_t t = 0; t < robot_tasks.size() && t < task_limit; ++t) {
    const TaskRef& task = robot_tasks[t];
    for (size_t h = 0; h < human_tasks.size(); ++h) {
      if (!human_done[h] && human_tasks[h].end_s <= task.start_s) {
        HumanDoes(scene, human_tasks[h]);
        human_done[h] = true;
      }
    }
    // The human's task meanwhile: the one running at the robot task's start, else the next to start.
    const TaskRef* concurrent = nullptr;
    for (size_t h = 0; h < human_tasks.size(); ++h) {
      if (human_done[h]) continue;
      if (concurrent == nullptr || human_tasks[h].start_s < concurrent->start_s) concurrent = &human_tasks[h];
    }
    action::ActionPlanningOptions options = OptionsOf(setting, seed * 1000 + t);
    auto world = collision::CollisionWorld::Create(cell.robot, scene, cell.acm);
    if (!world.ok()) throw std::runtime_error(std::string(world.status().message()));
    if (concurrent) {
      // The human's arm stops short of the robot where it stands (e.g. still over the slot it just filled),
      // by the safety margin, as the server poses it.
      auto reaching = action::HumanForPlanning({false, concurrent->slot}, scene, *world, q, options.safety);
      if (!reaching.ok()) throw std::runtime_error(std::string(reaching.status().message()));
      options.human = *std::move(reaching);
    } else {
      options.human = action::HumanPosture(scene.human);
    }
    options.path_cache = cache;
    action::ObjectSelector selector;
    selector.tags = {{"color", task.colour}};
    const auto started = std::chrono::steady_clock::now();
    auto plan = action::PlanAction(scene, *world, *cell.ik, Action(), selector, task.slot, q, options, Termination{});
    double failed_attempt_s = 0.0;
    if (!plan.ok() && concurrent) {
      // The human's arm is where the robot must go: the robot waits for it to withdraw, then plans again.
      failed_attempt_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      ++run.waits;
      std::cerr << setting.name << " seed " << seed << " task " << task.slot << " waits for the human: " << plan.status() << "\n";
      options.human = action::HumanPosture(scene.human);
      plan = action::PlanAction(scene, *world, *cell.ik, Action(), selector, task.slot, q, options, Termination{});
    }
    const double attempts_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (paired) {
      auto single_options = options;
      single_options.strategy = action::ActionStrategy::kSingleGoal;
      auto lookahead_options = options;
      lookahead_options.strategy = action::ActionStrategy::kLookahead;
      const auto single = action::PlanAction(scene, *world, *cell.ik, Action(), selector, task.slot, q, single_options, Termination{});
      const auto look = action::PlanAction(scene, *world, *cell.ik, Action(), selector, task.slot, q, lookahead_options, Termination{});
      const double nan = std::nan("");
      if (std::getenv("TANDEM_BENCH_DEBUG")) {
        for (const absl::StatusOr<action::ActionPlan>* p : {&std::as_const(plan), &single, &look}) {
          if (!p->ok()) continue;
          std::cerr << "   paired " << task.slot << " " << (*p)->object_id << " g" << (*p)->grasp_index << ":";
          for (const auto& m : (*p)->movements) {
            if (!m.trajectory.samples.empty()) std::cerr << " " << m.name << "=" << Number(m.cost_rad, 2);
          }
          std::cerr << " total " << Number((*p)->cost_rad, 2) << "\n";
        }
      }
      paired->multi.push_back(plan.ok() ? plan->cost_rad : nan);
      paired->single.push_back(single.ok() ? single->cost_rad : nan);
      paired->lookahead.push_back(look.ok() ? look->cost_rad : nan);
    }
    if (!plan.ok()) {
      // Not planned within the strategy's budget, even once the human withdrew: a failure, counted. The
      // task must still be done, so it is planned again as an executive would, with the reference's budget
      // per movement, and its distance counts: every run's sum then covers the same tasks, and a strategy
      // gains nothing by failing the hard ones (single-goal's sums used to leave its failures out).
      ++run.failures;
      std::cerr << setting.name << " seed " << seed << " task " << task.slot << ": " << plan.status()
                << "; planned again with " << kRetryBudgetS << " s per movement\n";
      failed_attempt_s = attempts_s;
      action::ActionPlanningOptions patient = options;
      patient.movement_budget_s = std::max(options.movement_budget_s, kRetryBudgetS);
      plan = action::PlanAction(scene, *world, *cell.ik, Action(), selector, task.slot, q, patient, Termination{});
    }
    TaskResult result = ResultOf(plan);
    if (plan.ok() && std::getenv("TANDEM_BENCH_DEBUG")) {
      std::cerr << "  " << setting.name << " " << task.slot << " " << plan->object_id << " g" << plan->grasp_index << ":";
      for (const auto& m : plan->movements) {
        if (!m.trajectory.samples.empty()) std::cerr << " " << m.name << "=" << Number(m.cost_rad, 2) << "/" << m.goal_count;
      }
      std::cerr << " total " << Number(plan->cost_rad, 2) << " plan " << Number(plan->planning_time_s, 2) << " s\n";
    }
    result.planning_s += failed_attempt_s;  // the attempt before the wait was planning time too
    run.exec_time_s += result.planning_s;
    if (plan.ok()) {
      run.distance_rad += plan->cost_rad;
      run.motion_time_s += plan->duration_s;
      run.exec_time_s += plan->duration_s;
      q = plan->movements.back().goal;
      Place(scene, plan->object_id, task.slot);
    } else {
      ++run.unplanned;
      std::cerr << setting.name << " seed " << seed << " task " << task.slot << " not planned: " << plan.status() << "\n";
      if (std::getenv("TANDEM_BENCH_DEBUG")) {
        collision::CollisionChecker checker(*world);
        (void)checker.SetHumanCapsules(options.human);
        for (const auto& c : checker.Contacts(q)) std::cerr << "   contact " << c.robot.name << " - " << collision::ToString(c.other.kind) << ":" << c.other.name << " depth " << c.penetration_depth << "\n";
      }
    }
    run.tasks.push_back(std::move(result));
  }
  return run;
}

struct StrategySummary {
  std::vector<double> distance, motion_time, exec_time, planning_per_action;
  // Per action, s: goal generation, its IK and collision checks, movement planning, parametrization.
  std::vector<double> goal_generation, ik, collision, planner, parametrization;
  int failures = 0;
  int unplanned = 0;
  int attempts = 0;  // tasks planned
  int waits = 0;
  int runs = 0;
  int moves = 0;
  int straight_moves = 0;
  std::map<std::string, int> sources;
};

StrategySummary Summarize(const std::vector<RunResult>& runs) {
  StrategySummary summary;
  for (const RunResult& run : runs) {
    ++summary.runs;
    summary.distance.push_back(run.distance_rad);
    summary.motion_time.push_back(run.motion_time_s);
    summary.exec_time.push_back(run.exec_time_s);
    summary.failures += run.failures;
    summary.unplanned += run.unplanned;
    summary.attempts += static_cast<int>(run.tasks.size());
    summary.waits += run.waits;
    for (const TaskResult& task : run.tasks) {
      if (!task.ok) continue;
      summary.planning_per_action.push_back(task.planning_s);
      summary.goal_generation.push_back(task.profile.goal_generation_s);
      summary.ik.push_back(task.profile.ik_s);
      summary.collision.push_back(task.profile.collision_s);
      summary.planner.push_back(task.profile.planner_s);
      summary.parametrization.push_back(task.profile.parametrization_s);
      summary.moves += task.moves;
      summary.straight_moves += task.straight_moves;
      for (const auto& [source, count] : task.sources) summary.sources[source] += count;
    }
  }
  return summary;
}

std::string StatJson(const std::vector<double>& values) {
  return "{\"mean\": " + Number(Mean(values), 4) + ", \"std\": " + Number(Stdev(values), 4) + "}";
}


// One cell's whole protocol; its JSON object's members (no braces) and its markdown section.
struct CellResult {
  std::string json;
  std::string md;
  StrategySummary multi;
};

// `full_runs`: runs per strategy of a full (not --quick) run; a quarter of them (at least one) also plan
// paired, and with fewer than 20 the goal-set sweep takes one seed over the first 10 tasks.
absl::StatusOr<CellResult> RunCell(const robot::RobotModel& robot_model, const model::Scene& scene,
                                   const std::string& cell_name, int full_runs, bool quick) {
  const int runs = quick ? 3 : full_runs;
  const int paired_runs = quick ? 1 : std::max(1, runs / 4);
  const double reference_budget_s = quick ? 2.0 : 10.0;
  const int sweep_tasks = quick ? 5 : (runs >= 20 ? kRobotTasks : 10);
  const int sweep_seeds = quick || runs < 20 ? 1 : 2;
  auto acm = collision::ComputeAllowedCollisionMatrix(robot_model, scene, {2000, 1});
  if (!acm.ok()) return acm.status();
  Cell cell{robot_model, std::make_shared<const robot::InverseKinematics>(robot_model), *acm, scene};

  // The fixed feasible task plan.
  process::MosaicModelOptions model_options;
  model_options.robot_duration = process::RobotJointMotionDuration(cell.ik, scene);
  model_options.human_duration = process::HumanReachDuration(scene.human);
  auto model = process::BuildMosaicModel(scene, model_options);
  if (!model.ok()) return model.status();
  std::vector<TaskRef> robot_tasks, human_tasks;
  std::uint64_t plan_seed = 0;
  double plan_makespan = 0.0;
  for (std::uint64_t seed = 1; seed <= 200 && plan_seed == 0; ++seed) {
    process::ProcessPlanningOptions feasible;
    feasible.strategy = timeline::Strategy::kFeasible;
    feasible.seed = seed;
    auto planned = process::PlanProcess(*model, feasible, Termination::After(2.0));
    if (!planned.ok()) continue;
    std::vector<TaskRef> robot_side, human_side;
    for (const auto& timeline : planned->plan.timelines) {
      if (timeline.worker_id.empty()) continue;
      for (const auto& token : timeline.tokens) {
        if (token.value.rfind("PickPlace_", 0) != 0) continue;
        TaskRef ref{token.value.substr(10), "", token.expected_start_s, token.expected_end_s};
        ref.colour = SlotOf(scene, ref.slot).required_tags.at("color");
        (timeline.worker_id == "robot" ? robot_side : human_side).push_back(ref);
      }
    }
    if (static_cast<int>(robot_side.size()) != kRobotTasks) continue;
    plan_seed = seed;
    plan_makespan = planned->plan.makespan_s;
    robot_tasks = robot_side;
    human_tasks = human_side;
  }
  if (plan_seed == 0) return absl::NotFoundError(StrCat("no feasible plan with ", kRobotTasks, " robot tasks in seeds 1..200"));
  const auto by_start = [](const TaskRef& a, const TaskRef& b) { return a.start_s < b.start_s; };
  std::sort(robot_tasks.begin(), robot_tasks.end(), by_start);
  std::sort(human_tasks.begin(), human_tasks.end(), by_start);
  std::cerr << cell_name << ": task plan FEASIBLE seed " << plan_seed << ", " << robot_tasks.size() << " robot / " << human_tasks.size()
            << " human tasks, expected makespan " << plan_makespan << " s\n";

  const std::vector<Setting> settings = {{"multi_goal", action::ActionStrategy::kMultiGoal},
                                         {"single_goal", action::ActionStrategy::kSingleGoal},
                                         {"precomputed", action::ActionStrategy::kPrecomputed},
                                         {"lookahead", action::ActionStrategy::kLookahead},
                                         {"joint_nearest_goal", action::ActionStrategy::kJointNearestGoal}};
  std::map<std::string, StrategySummary> summaries;
  Paired paired;
  action::OfflinePhaseReport offline;
  action::PathCacheStatistics cache_statistics;
  for (const Setting& setting : settings) {
    std::vector<RunResult> results;
    std::unique_ptr<action::PathCache> cache;
    if (setting.strategy == action::ActionStrategy::kPrecomputed) {
      // The offline phase, on the scene as set up, for the colours the plan gives the robot.
      auto world = collision::CollisionWorld::Create(cell.robot, cell.initial, cell.acm);
      if (!world.ok()) return world.status();
      cache = std::make_unique<action::PathCache>(*world);
      action::OfflinePhaseOptions offline_options;
      const action::ActionPlanningOptions online = OptionsOf(setting, 1);
      offline_options.movement = online.movement;
      offline_options.movement_budget_s = online.movement_budget_s;
      offline_options.safety = online.safety;
      std::set<std::string> colours;
      for (const TaskRef& task : robot_tasks) colours.insert(task.colour);
      for (const std::string& colour : colours) offline_options.tags.push_back({{"color", colour}});
      auto phase = action::PrecomputePaths(*cache, cell.initial, *cell.ik, Action(), cell.initial.robot.positions,
                                           offline_options, Termination{});
      if (!phase.ok()) return phase.status();
      offline = *phase;
      std::cerr << cell_name << ": offline phase " << offline.time_s << " s, " << offline.paths << " paths ("
                << offline.failures << " without a solution, " << offline.straight << " straight)\n";
    }
    for (int r = 1; r <= runs; ++r) {
      Paired* pairing = setting.strategy == action::ActionStrategy::kMultiGoal && r <= paired_runs ? &paired : nullptr;
      results.push_back(Execute(cell, robot_tasks, human_tasks, setting, r, cache.get(), pairing));
      std::cerr << setting.name << " run " << r << ": " << results.back().distance_rad << " rad, "
                << results.back().exec_time_s << " s\n";
    }
    if (cache) cache_statistics = cache->statistics();
    summaries[setting.name] = Summarize(results);
  }
  const Setting reference_setting{"reference", action::ActionStrategy::kMultiGoal, reference_budget_s, false};
  const RunResult reference = Execute(cell, robot_tasks, human_tasks, reference_setting, 1, nullptr, nullptr);
  std::cerr << "reference: " << reference.distance_rad << " rad\n";

  // Planning time and cost against the goal-set size.
  const std::vector<int> sizes = {1, 2, 5, 10, 20, 50, 100, 200};
  std::vector<std::pair<double, double>> sweep;  // (median planning s per action, mean cost rad per action)
  for (int size : sizes) {
    Setting setting{"sweep", action::ActionStrategy::kMultiGoal};
    setting.max_goals = size;
    std::vector<double> times, costs;
    for (int s = 1; s <= sweep_seeds; ++s) {
      const RunResult run = Execute(cell, robot_tasks, human_tasks, setting, s, nullptr, nullptr, sweep_tasks);
      for (const TaskResult& task : run.tasks) {
        if (!task.ok) continue;
        times.push_back(task.planning_s);
        costs.push_back(task.cost_rad);
      }
    }
    sweep.push_back({Median(times), Mean(costs)});
    std::cerr << "goal set " << size << ": " << sweep.back().first << " s, " << sweep.back().second << " rad\n";
  }

  // Paired comparisons on identical problems.
  int single_better = 0, lookahead_worse = 0, compared = 0;
  std::vector<double> single_ratio, lookahead_ratio;
  for (size_t i = 0; i < paired.multi.size(); ++i) {
    if (std::isnan(paired.multi[i]) || std::isnan(paired.single[i]) || std::isnan(paired.lookahead[i])) continue;
    ++compared;
    if (paired.multi[i] > paired.single[i] * 1.05) ++single_better;
    if (paired.lookahead[i] > paired.multi[i] * 1.05) ++lookahead_worse;
    single_ratio.push_back(paired.multi[i] / paired.single[i]);
    lookahead_ratio.push_back(paired.lookahead[i] / paired.multi[i]);
  }

  // JSON.
  std::ostringstream json;
  json << "\"scene\": \"" << scene.name << "\", \"runs\": " << runs << ", \"paired_runs\": " << paired_runs
       << ", \"goal_set_sweep\": {\"tasks\": " << sweep_tasks << ", \"seeds\": " << sweep_seeds << "}"
       << ",\n  \"task_plan\": {\"strategy\": \"feasible\", \"seed\": " << plan_seed << ", \"robot_tasks\": " << robot_tasks.size()
       << ", \"human_tasks\": " << human_tasks.size() << ", \"expected_makespan_s\": " << Number(plan_makespan, 2)
       << "},\n  \"budget_per_movement_s\": 1.0,\n  \"strategies\": {";
  bool first = true;
  for (const Setting& setting : settings) {
    const StrategySummary& s = summaries[setting.name];
    json << (first ? "" : ",") << "\n    \"" << setting.name << "\": {\"distance_rad\": " << StatJson(s.distance)
         << ", \"motion_time_s\": " << StatJson(s.motion_time) << ", \"exec_time_s\": " << StatJson(s.exec_time)
         << ", \"planning_time_s_per_action\": {\"median\": " << Number(Median(s.planning_per_action), 4)
         << ", \"mean\": " << Number(Mean(s.planning_per_action), 4) << "}, \"failed_tasks\": " << s.failures
         << ", \"unplanned_tasks\": " << s.unplanned << ", \"waits_for_human\": " << s.waits
         << ", \"straight_segment_movements\": " << Number(s.moves ? double(s.straight_moves) / s.moves : 0.0, 4)
         << ", \"path_sources\": {";
    bool first_source = true;
    for (const auto& [source, count] : s.sources) {
      json << (first_source ? "" : ", ") << "\"" << source << "\": " << count;
      first_source = false;
    }
    json << "}";
    json << ", \"success_rate\": " << Number(s.attempts ? 1.0 - double(s.failures) / s.attempts : 0.0, 4);
    if (setting.strategy == action::ActionStrategy::kPrecomputed) {
      json << ", \"offline_phase\": {\"time_s\": " << Number(offline.time_s, 2) << ", \"planning_time_s\": "
           << Number(offline.planning_time_s, 2) << ", \"paths\": " << offline.paths << ", \"without_solution\": "
           << offline.failures << ", \"straight\": " << offline.straight << ", \"cubes\": " << offline.cubes
           << ", \"slot_points\": " << offline.slot_points << "}, \"online_fallbacks\": " << cache_statistics.fallbacks
           << ", \"online_misses\": " << cache_statistics.misses << ", \"replayed\": " << cache_statistics.hits;
    }
    json << "}";
    first = false;
  }
  json << ",\n    \"reference\": {\"distance_rad\": {\"mean\": " << Number(reference.distance_rad, 4)
       << ", \"std\": 0}, \"motion_time_s\": {\"mean\": " << Number(reference.motion_time_s, 4)
       << ", \"std\": 0}, \"budget_per_movement_s\": " << reference_budget_s
       << ", \"failed_tasks\": " << reference.failures << ", \"unplanned_tasks\": " << reference.unplanned
       << "}\n  },\n  \"paired\": {\"tasks\": " << compared
       << ", \"multi_over_single_cost_ratio_mean\": " << Number(Mean(single_ratio), 4)
       << ", \"tasks_multi_worse_than_single_by_5pct\": " << single_better
       << ", \"lookahead_over_multi_cost_ratio_mean\": " << Number(Mean(lookahead_ratio), 4)
       << ", \"tasks_lookahead_worse_than_multi_by_5pct\": " << lookahead_worse << "},\n  \"goal_set_size\": [";
  for (size_t i = 0; i < sizes.size(); ++i) {
    json << (i ? ", " : "") << "{\"goals\": " << sizes[i] << ", \"planning_time_s_per_action_median\": "
         << Number(sweep[i].first, 4) << ", \"cost_rad_per_action_mean\": " << Number(sweep[i].second, 4) << "}";
  }
  json << "]";
  // Markdown.
  std::ostringstream md;
  md << "### " << cell_name << " (" << scene.name << ")\n\nExperiment 2: " << robot_tasks.size() << " robot tasks of the FEASIBLE plan (seed " << plan_seed
     << "), " << runs << " runs per strategy, 1 s budget per movement, human reaching for its concurrent task.\n\n";
  md << "| strategy | distance (rad) | motion time (s) | exec time, planning included (s) | planning / action, median "
        "(s) | mean (s) | tasks planned in the budget | waits for the human | straight-segment movements | paper "
        "distance | paper exec | paper planning |\n";
  md << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const Setting& setting : settings) {
    const StrategySummary& s = summaries[setting.name];
    const auto paper = kPaper.find(setting.name);
    md << "| " << setting.name << " | " << Number(Mean(s.distance), 1) << " ± " << Number(Stdev(s.distance), 1) << " | "
       << Number(Mean(s.motion_time), 1) << " ± " << Number(Stdev(s.motion_time), 1) << " | "
       << Number(Mean(s.exec_time), 1) << " ± " << Number(Stdev(s.exec_time), 1) << " | "
       << Number(Median(s.planning_per_action), 3) << " | " << Number(Mean(s.planning_per_action), 3) << " | "
       << s.attempts - s.failures << " / " << s.attempts;
    if (s.failures > 0) md << " (" << s.failures - s.unplanned << " more with " << kRetryBudgetS << " s)";
    md << " | " << s.waits << " | "
       << Number(s.moves ? 100.0 * s.straight_moves / s.moves : 0.0, 1) << " % | ";
    if (paper != kPaper.end()) {
      md << paper->second.distance_rad << " | " << paper->second.exec_time_s << " | "
         << (paper->second.planning_s_per_action >= 0 ? Number(paper->second.planning_s_per_action, 3) : "-") << " |\n";
    } else {
      md << "- | - | - |\n";
    }
  }
  md << "| reference (" << reference_budget_s << " s / movement, 1 run) | " << Number(reference.distance_rad, 1)
     << " | " << Number(reference.motion_time_s, 1) << " | - | - | - | " << reference.tasks.size() - reference.failures
     << " / " << reference.tasks.size() << " | " << reference.waits << " | - | - | - | - |\n\n";
  const double multi = Mean(summaries["multi_goal"].distance);
  const auto change = [&](const std::string& name) {
    return Number(100.0 * (multi / Mean(summaries[name].distance) - 1.0), 1) + " %";
  };
  md << "Multi-goal distance against single-goal " << change("single_goal") << ", against pre-computed "
     << change("precomputed") << " (paper: -48 %); against the reference "
     << Number(100.0 * (multi / reference.distance_rad - 1.0), 1) << " %. Look-ahead against greedy multi-goal: "
     << Number(100.0 * (Mean(summaries["lookahead"].distance) / multi - 1.0), 1) << " %.\n\n";
  const auto per_task = [&](const std::string& name) {
    return Number(Mean(summaries[name].distance) / static_cast<double>(robot_tasks.size()), 2);
  };
  md << "Distance per task: multi-goal " << per_task("multi_goal") << " rad, single-goal " << per_task("single_goal")
     << " rad, joint-nearest goal " << per_task("joint_nearest_goal")
     << " rad (paper: " << Number(kPaper.at("multi_goal").distance_rad / kRobotTasks, 2) << " and "
     << Number(kPaper.at("single_goal").distance_rad / kRobotTasks, 2) << ").\n\n";
  md << "Paired, on " << compared << " identical problems: multi/single cost ratio " << Number(Mean(single_ratio), 3)
     << " (multi worse by > 5 % on " << single_better << "), look-ahead/multi " << Number(Mean(lookahead_ratio), 3)
     << " (look-ahead worse by > 5 % on " << lookahead_worse << ").\n\n";
  md << "Pre-computed: offline phase " << Number(offline.time_s, 1) << " s (" << Number(offline.planning_time_s, 1)
     << " s planning) for " << offline.paths << " paths between the key points of " << offline.cubes << " cubes and "
     << offline.slot_points << " (slot, grasp) points, " << offline.failures << " without a solution, "
     << offline.straight << " straight; online path sources";
  for (const auto& [source, count] : summaries["precomputed"].sources) md << " " << source << " " << count;
  md << ".\n\n| goals per movement | planning / action, median (s) | cost / action, mean (rad) |\n|---:|---:|---:|\n";
  for (size_t i = 0; i < sizes.size(); ++i) {
    md << "| " << sizes[i] << " | " << Number(sweep[i].first, 3) << " | " << Number(sweep[i].second, 2) << " |\n";
  }

  return CellResult{json.str(), md.str(), summaries["multi_goal"]};
}

}  // namespace

int main(int argc, char** argv) {
  const auto arguments = bench::ParseDriverArguments(argc, argv, "action_planning");
  if (!arguments) return 2;
  auto robot = robot::RobotModel::FromUrdfFile(arguments->data_dir + "/robot/ur5_track.urdf");
  if (!robot.ok()) {
    std::cerr << robot.status() << "\n";
    return 1;
  }
  // The open cell of the earlier runs, 20 runs per strategy; the cluttered one, where the choice of goal
  // matters, 5: its orange transfers are searched by RRT* for their whole budget, about a minute of
  // planning per run; the two-sided one (the robot's supply in bins behind it and at the ends of its track),
  // 5 likewise.
  struct CellSetting {
    std::string name, scene;
    int runs;
  };
  const std::vector<CellSetting> cells = {
      {"open", "mosaic-50", 20}, {"cluttered", "mosaic-50-cluttered", 5}, {"two_sided", "mosaic-50-two-sided", 5}};
  std::map<std::string, CellResult> results;
  for (const auto& [cell_name, scene_name, full_runs] : cells) {
    // TANDEM_BENCH_CELL=NAME runs that cell alone, for debugging; the results then lack the other.
    if (const char* only = std::getenv("TANDEM_BENCH_CELL"); only != nullptr && cell_name != only) continue;
    const auto scene = bench::LoadScene(arguments->data_dir, scene_name);
    if (!scene.ok()) {
      std::cerr << scene.status() << "\n";
      return 1;
    }
    auto result = RunCell(*robot, *scene, cell_name, full_runs, arguments->quick);
    if (!result.ok()) {
      std::cerr << cell_name << ": " << result.status() << "\n";
      return 1;
    }
    results[cell_name] = *std::move(result);
  }

  // The open cell's keys at the top, as before; both cells under "cells"; multi-goal's profile on the open
  // cell, medians per action in milliseconds.
  const StrategySummary& m = results["open"].multi;
  auto ms = [](const std::vector<double>& v) { return Number(1000.0 * Median(v), 2); };
  std::ostringstream json;
  json << "{\n  \"benchmark\": \"action_planning\",\n  \"quick\": " << (arguments->quick ? "true" : "false") << ",\n  "
       << results["open"].json << ",\n  \"cells\": {";
  for (size_t i = 0; i < cells.size(); ++i) {
    json << (i ? "," : "") << "\n    \"" << cells[i].name << "\": {" << results[cells[i].name].json << "}";
  }
  json << "\n  },\n  \"profile\": {\"cell\": \"open\", \"strategy\": \"multi_goal\", \"goal_generation_ms\": "
       << ms(m.goal_generation) << ", \"ik_ms\": " << ms(m.ik) << ", \"collision_ms\": " << ms(m.collision)
       << ", \"planner_ms\": " << ms(m.planner) << ", \"parametrization_ms\": " << ms(m.parametrization) << "},\n  \"paper\": {";
  bool first = true;
  for (const auto& [name, row] : kPaper) {
    json << (first ? "" : ", ") << "\"" << name << "\": {\"distance_rad\": " << row.distance_rad
         << ", \"exec_time_s\": " << row.exec_time_s;
    if (row.planning_s_per_action >= 0) json << ", \"planning_time_s_per_action\": " << row.planning_s_per_action;
    json << "}";
    first = false;
  }
  json << "}\n}\n";
  std::ofstream(arguments->out_file) << json.str();

  std::ostringstream md;
  for (const CellSetting& cell : cells) md << results[cell.name].md << "\n";
  md << "Where multi-goal's planning time per action goes on the open cell (medians): goal generation "
     << ms(m.goal_generation) << " ms (inverse kinematics " << ms(m.ik) << " ms, collision checks of its solutions "
     << ms(m.collision) << " ms), movement planning " << ms(m.planner) << " ms, time parametrization "
     << ms(m.parametrization) << " ms.\n";
  std::ofstream(arguments->markdown_file) << md.str();
  return 0;
}
