#include "core/cell/duration_estimate.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <optional>
#include <random>
#include <set>
#include <thread>
#include <variant>

#include "core/action/human_posture.h"
#include "core/action/pick_and_place.h"
#include "core/cell/plan_playback.h"
#include "core/collision/collision_checker.h"
#include "core/common/fnv1a.h"
#include "core/common/stopwatch.h"
#include "core/common/str_cat.h"
#include "core/model/eigen_pose.h"
#include "core/process/duration_history.h"
#include "core/process/mosaic_model.h"
#include "core/robot/joint_vector.h"

namespace tandem::cell {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// The robot's links, its gripper and a carried cube lie within this of the link frames' origins, metres
// (the UR5's forearm is 0.39 m between origins with a 6 cm radius; the gripper and cube reach 0.2 m past
// the flange): what the swept-box test of a robot and a human task inflates the origins by.
constexpr double kRobotReachBeyondOrigins_m = 0.30;
// The swept boxes are sampled this often along a motion, seconds.
constexpr double kSweepSample_s = 0.1;

struct RobotTaskInput {
  std::string task_id;
  const model::Slot* slot = nullptr;
};

struct HumanTaskInput {
  std::string task_id;
  std::string slot_label;
  HumanTaskMotion motion;
};

// A human task's synergy entry for a robot task; a blocking one's extra_s is the wait before the start,
// not a slowdown.
struct Interference {
  model::SynergyEntry entry;
  const HumanTaskInput* human = nullptr;
};

// One planned and monitored sample of a robot task.
struct Sample {
  bool planned = false;
  bool stopped = false;            // not planned because the estimate's termination came
  double duration_s = kInfinity;   // monitored, beside the idle human
  std::vector<double> at_work_s;   // monitored, beside the human at work (finite ones only)
  std::vector<double> end;         // where the robot stands after it
  std::optional<RobotTaskAction> action;
  std::vector<std::vector<double>> place_goals;  // the configurations its placing movements end at
  collision::AttachedObject carried;             // the cube as the gripper holds it while placing
};

struct Box {
  Eigen::Vector3d lower = Eigen::Vector3d::Constant(kInfinity);
  Eigen::Vector3d upper = Eigen::Vector3d::Constant(-kInfinity);
  void Add(const Eigen::Vector3d& p, double radius) {
    lower = lower.cwiseMin(p - Eigen::Vector3d::Constant(radius));
    upper = upper.cwiseMax(p + Eigen::Vector3d::Constant(radius));
  }
  double DistanceTo(const Box& other) const {
    const Eigen::Vector3d gap = (other.lower - upper).cwiseMax(lower - other.upper).cwiseMax(0.0);
    return gap.norm();
  }
};

// Runs body(i, worker) for i in [0, n) on `threads` threads; stops handing out work once `stop` says so.
template <typename Body>
void ParallelFor(int n, int threads, const Termination& termination, Body body) {
  std::atomic<int> next{0};
  auto work = [&](int worker) {
    for (int i = next++; i < n; i = next++) {
      if (termination.Expired() || termination.Cancelled()) return;
      body(i, worker);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (std::thread& thread : pool) thread.join();
}

absl::Status Stopped(const Termination& termination) {
  if (termination.Cancelled() && !termination.CancelledByDeadline()) {
    return absl::CancelledError("the duration estimate was cancelled");
  }
  if (termination.Expired() || termination.Cancelled()) {
    return absl::DeadlineExceededError("the duration estimate did not finish before the deadline; nothing was kept");
  }
  return absl::OkStatus();
}

Eigen::Vector3d ToEigen(const model::Vector3& v) { return {v.x, v.y, v.z}; }

// The box a robot action sweeps in the cell frame: its link origins along the playback, inflated.
Box SweptBox(const RobotTaskAction& action, const robot::Kinematics& kinematics, const Eigen::Isometry3d& base) {
  Box box;
  std::vector<Eigen::Isometry3d> links(static_cast<size_t>(kinematics.num_links()));
  const double duration = action.playback.duration_s();
  for (double t = 0.0;; t += kSweepSample_s) {
    const std::vector<double> q = action.playback.PositionAt(std::min(t, duration));
    kinematics.LinkPoses(q, links);
    for (const Eigen::Isometry3d& link : links) box.Add(base * link.translation(), kRobotReachBeyondOrigins_m);
    if (t >= duration) break;
  }
  return box;
}

// The box a human task's capsules sweep (its idle posture included: it starts and ends there).
Box SweptBox(const HumanTaskMotion& motion) {
  Box box;
  for (double t = 0.0;; t += kSweepSample_s) {
    for (const collision::HumanCapsule& capsule : motion.At(std::min(t, motion.duration_s())).capsules) {
      const Eigen::Vector3d axis = capsule.pose.linear().col(2) * (0.5 * capsule.length);
      box.Add(capsule.pose.translation() + axis, capsule.radius);
      box.Add(capsule.pose.translation() - axis, capsule.radius);
    }
    if (t >= motion.duration_s()) break;
  }
  return box;
}

// The estimate's share of the seeded randomness for one (task, sample): the same whatever the threads.
std::mt19937_64 RandomFor(std::uint64_t seed, size_t task, int sample) {
  std::seed_seq sequence{seed, static_cast<std::uint64_t>(task), static_cast<std::uint64_t>(sample)};
  return std::mt19937_64(sequence);
}

std::set<std::string> WorkerIdsOf(const model::ProcessModel& model, model::WorkerKind kind) {
  std::set<std::string> ids;
  for (const model::Worker& worker : model.workers) {
    if (worker.kind == kind) ids.insert(worker.id);
  }
  return ids;
}

absl::StatusOr<std::vector<RobotTaskInput>> RobotTasksOf(const model::ProcessModel& model, const model::Scene& scene) {
  const std::set<std::string> robots = WorkerIdsOf(model, model::WorkerKind::kRobot);
  std::vector<RobotTaskInput> tasks;
  for (const model::Task& task : model.tasks) {
    const bool robot = std::any_of(task.durations.begin(), task.durations.end(),
                                   [&](const model::TaskDuration& d) { return robots.count(d.worker_id) > 0; });
    if (!robot) continue;
    const std::optional<std::string> label = process::SlotOfMosaicTask(task.id);
    const model::Slot* slot = label ? model::FindSlot(scene, *label) : nullptr;
    if (slot == nullptr) {
      return absl::InvalidArgumentError(
          StrCat("model.tasks: robot task ", task.id, " is no pick-and-place into a slot of the stored scene"));
    }
    tasks.push_back({task.id, slot});
  }
  return tasks;
}

std::vector<const model::Object*> FreeCubesFor(const model::Scene& scene, const model::Slot& slot) {
  std::vector<const model::Object*> free;
  for (const model::Object& object : scene.objects) {
    if (object.state == model::ObjectState::kFree && model::HasAllTags(object.tags, slot.required_tags)) {
      free.push_back(&object);
    }
  }
  return free;
}

// Every human task's motion: the cube the cell's human takes, in the model's nominal duration at `pace`.
std::vector<HumanTaskInput> HumanTasksOf(const model::ProcessModel& model, const model::Scene& scene,
                                         const HumanMotionOptions& options, double pace) {
  const std::set<std::string> humans = WorkerIdsOf(model, model::WorkerKind::kHuman);
  std::vector<HumanTaskInput> tasks;
  for (const model::Task& task : model.tasks) {
    const std::optional<std::string> label = process::SlotOfMosaicTask(task.id);
    const model::Slot* slot = label ? model::FindSlot(scene, *label) : nullptr;
    if (slot == nullptr) continue;  // no motion to stand for it: it interferes with nothing it can be said of
    for (const model::TaskDuration& duration : task.durations) {
      if (!humans.count(duration.worker_id)) continue;
      const model::Object* cube = CubeTheHumanTakes(FreeCubesFor(scene, *slot), scene.human);
      if (cube == nullptr) continue;
      tasks.push_back({task.id, slot->label,
                       HumanTaskMotion(scene.human, ToEigen(cube->pose.position), ToEigen(slot->pose.position),
                                       pace * duration.nominal_s, options)});
      break;
    }
  }
  return tasks;
}

// A robot task's nominal duration and its bound, from the durations of its samples (`task.samples_s`,
// not empty) and beside the human at work (`task.at_work_samples_s`), and the human tasks that interfere.
void SetTaskBound(const std::vector<Interference>& synergy, const DurationEstimateOptions& options,
                  RobotTaskEstimate& task) {
  double interference = 0.0;
  int interfering = 0;
  for (const Interference& entry : synergy) {
    if (entry.entry.blocking) {
      ++task.blocking_human_tasks;
      continue;
    }
    task.worst_interference_s = std::max(task.worst_interference_s, entry.entry.extra_s);
    interference += entry.entry.extra_s;
    ++interfering;
  }
  const auto [shortest, longest] = std::minmax_element(task.samples_s.begin(), task.samples_s.end());
  const auto mean_of = [](const std::vector<double>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  };
  const double mean = mean_of(task.samples_s);
  const double margin = std::max(options.margin_fraction * *longest, options.min_margin_s);
  // The human works beside the robot nearly all the time: the plan expects the mean beside the human at
  // work. The bound reaches below the shortest idle sample by the margin, and above by the margin past
  // the most of: the longest idle sample plus what the human tasks it can overlap may add (a robot task
  // shorter than the human's overlaps two of them at most, each adding up to the worst s_ij, which a
  // human task begun together with the robot's gives), and the durations at work, whose tail (a human
  // task begun as the robot places beside it) a few draws seldom reach: their mean plus at_work_sigmas
  // standard deviations, or the longest.
  const double at_work = task.at_work_samples_s.empty() ? mean + (interfering == 0 ? 0.0 : interference / interfering)
                                                        : mean_of(task.at_work_samples_s);
  task.expected_interference_s = std::max(0.0, at_work - mean);
  task.nominal_s = mean + task.expected_interference_s;
  double at_work_tail = 0.0;
  if (!task.at_work_samples_s.empty()) {
    double variance = 0.0;
    for (double d : task.at_work_samples_s) variance += (d - at_work) * (d - at_work);
    variance /= static_cast<double>(task.at_work_samples_s.size());
    at_work_tail = std::max(*std::max_element(task.at_work_samples_s.begin(), task.at_work_samples_s.end()),
                            at_work + options.at_work_sigmas * std::sqrt(variance));
  }
  const double lowest = *shortest - margin;
  const double highest =
      std::max(*longest + options.overlapped_human_tasks * task.worst_interference_s, at_work_tail) + margin;
  task.delta_s = std::min(task.nominal_s, std::max(task.nominal_s - lowest, highest - task.nominal_s));
}

// The estimator's state across its phases.
class Estimator {
 public:
  Estimator(const model::Scene& scene, std::shared_ptr<const collision::CollisionWorld> world,
            const robot::RobotModel& robot, const robot::InverseKinematics& ik, const DurationEstimateOptions& options,
            const Termination& termination)
      : scene_(scene), world_(std::move(world)), robot_(robot), ik_(ik), options_(options), termination_(termination) {}

  absl::StatusOr<DurationEstimate> Run(const model::ProcessModel& model, const EstimateProgress& progress);

 private:
  // Plans and monitors sample `s` of robot task `t` from `start` with `excluded` cubes taken already,
  // around the mannequin reaching for `reach_slot` (empty: standing with its arms hanging).
  Sample PlanSample(size_t t, int s, const model::RobotConfiguration& start, std::set<std::string> excluded,
                    const std::string& reach_slot, SeparationMonitor& monitor) const;
  // The later samples' starts (ends of other tasks' first samples) and taken cubes. The last one is
  // planned as the executive plans beside a human task under way: around the mannequin reaching for the
  // slot of one of the human tasks that interfere with this one (`interfering`), if any.
  Sample PlanLaterSample(size_t t, int s, const std::vector<std::string>& interfering, SeparationMonitor& monitor) const;
  std::vector<Interference> SynergyOf(size_t t, SeparationMonitor& monitor, const std::vector<Box>& human_boxes) const;
  // Whether the robot's placing configurations of its first sample collide with the mannequin reaching
  // for `human`'s slot from where the person stands, at half or more of the instants of that task: an
  // action planned beside it would fail more often than not, and the robot waits.
  bool BlockedBy(const Sample& sample, const HumanTaskInput& human, collision::CollisionChecker& checker) const;
  // Plays each planned sample of robot task `t` beside the human at work: the task under way when the
  // robot starts is one that does not block it (the executive waits for those to end); those the human
  // starts meanwhile are any but its own, blocking ones too (the robot then holds while the human reaches).
  void PlayBesideTheHumanAtWork(size_t t, const std::vector<Interference>& synergy, SeparationMonitor& monitor);
  // One draw of the human's work: a task of `first` under way by a drawn share (none to draw from: the
  // human starts one of `next` a drawn moment later), then tasks of `next` one after another, until
  // `cover_s` past the robot's start. `next` is not empty.
  std::vector<ScheduledHumanTask> HumanAtWork(std::mt19937_64& random, const std::vector<const HumanTaskMotion*>& first,
                                              const std::vector<const HumanTaskMotion*>& next, double cover_s) const;
  double Limit(const RobotTaskAction& action) const { return 10.0 * action.playback.duration_s() + 60.0; }
  // The samples of every robot task (first from the stored configuration, later ones from where first
  // ones end), their interference with the human's tasks and their durations beside the human at work.
  absl::StatusOr<std::vector<std::vector<Interference>>> SampleEveryTask(const EstimateProgress& progress);

  const model::Scene& scene_;
  std::shared_ptr<const collision::CollisionWorld> world_;
  const robot::RobotModel& robot_;
  const robot::InverseKinematics& ik_;
  const DurationEstimateOptions& options_;
  const Termination& termination_;
  std::vector<RobotTaskInput> robot_tasks_;
  std::vector<HumanTaskInput> human_tasks_;
  std::vector<std::vector<Sample>> samples_;  // [task][sample]
};

Sample Estimator::PlanSample(size_t t, int s, const model::RobotConfiguration& start, std::set<std::string> excluded,
                             const std::string& reach_slot, SeparationMonitor& monitor) const {
  const model::Slot& slot = *robot_tasks_[t].slot;
  action::PickAndPlaceRequest request;
  request.object = {slot.required_tags, {}, std::move(excluded)};
  request.slot_label = slot.label;
  request.start = start;
  // Kept clear of as the executive's online planning keeps clear of it; the slowdowns beside its tasks are
  // the synergy's.
  request.human = {false, reach_slot};
  request.strategy = action::ActionStrategy::kMultiGoal;
  request.movement_budget_s = options_.movement_budget_s;
  // Around a reaching mannequin the search runs to its cap instead of converging on a straight line; a
  // quarter of it finds the detour, a little longer than polished, which errs on the side of the bound.
  request.max_iterations = reach_slot.empty() ? options_.max_iterations_per_movement
                                              : std::max<std::int64_t>(1, options_.max_iterations_per_movement / 4);
  request.seed = RandomFor(options_.seed, t, s)();
  if (request.seed == 0) request.seed = 1;
  Sample sample;
  auto plan = action::PlanPickAndPlace(scene_, world_, ik_, request, nullptr, termination_);
  if (!plan.ok()) {
    // A movement's own budget running out is a sample not planned; the estimate's deadline is the end of it.
    sample.stopped =
        absl::IsCancelled(plan.status()) || (absl::IsDeadlineExceeded(plan.status()) && termination_.Expired());
    return sample;
  }
  auto from = robot::JointVector(robot_, start, "start");
  if (!from.ok()) return sample;
  for (const action::PlannedMovement& movement : plan->movements) {
    if (movement.name == "pre_place" || movement.name == "place") sample.place_goals.push_back(movement.goal);
    if (movement.name != "place") continue;
    // At the place goal the cube stands on the slot: that gives where the gripper holds it.
    const Eigen::Isometry3d tip = model::ToIsometry(scene_.robot_base) * ik_.kinematics().TipPose(movement.goal);
    sample.carried.id = plan->object_id;
    sample.carried.pose_in_link = tip.inverse() * model::ToIsometry(slot.pose);
    for (const model::Object& object : scene_.objects) {
      if (object.id == plan->object_id) sample.carried.shape = model::Box{object.size};
    }
  }
  auto playback = PlaybackOf(*plan, *from);
  if (!playback.ok()) return sample;
  RobotTaskAction action{robot_tasks_[t].task_id, *std::move(playback), *from};
  sample.duration_s = MonitoredDuration(monitor, action, nullptr, scene_.human, options_.human, options_.step_s, Limit(action));
  sample.planned = std::isfinite(sample.duration_s);
  sample.end = action.playback.PositionAt(action.playback.duration_s());
  sample.action = std::move(action);
  return sample;
}

Sample Estimator::PlanLaterSample(size_t t, int s, const std::vector<std::string>& interfering,
                                  SeparationMonitor& monitor) const {
  std::mt19937_64 random = RandomFor(options_.seed ^ 0x5eedULL, t, s);
  // Where the robot may stand when the task begins: after another robot task (the first samples' ends).
  std::vector<size_t> others;
  for (size_t o = 0; o < robot_tasks_.size(); ++o) {
    if (o != t && samples_[o][0].planned) others.push_back(o);
  }
  model::RobotConfiguration start = scene_.robot;
  if (!others.empty()) {
    const size_t other = others[std::uniform_int_distribution<size_t>(0, others.size() - 1)(random)];
    start = {robot_.joint_names(), samples_[other][0].end};
  }
  // A share of the matching cubes already used by earlier tasks (at least one left).
  std::vector<const model::Object*> cubes = FreeCubesFor(scene_, *robot_tasks_[t].slot);
  std::shuffle(cubes.begin(), cubes.end(), random);
  const double taken = std::uniform_real_distribution<double>(0.0, 1.0)(random);
  const auto count = std::min(cubes.size() - std::min<size_t>(cubes.size(), 1),
                              static_cast<size_t>(taken * static_cast<double>(cubes.size())));
  std::set<std::string> excluded;
  for (size_t i = 0; i < count; ++i) excluded.insert(cubes[i]->id);
  std::string reach_slot;
  if (s == options_.samples_per_task - 1 && !interfering.empty()) {
    reach_slot = interfering[std::uniform_int_distribution<size_t>(0, interfering.size() - 1)(random)];
  }
  return PlanSample(t, s, start, std::move(excluded), reach_slot, monitor);
}

bool Estimator::BlockedBy(const Sample& sample, const HumanTaskInput& human, collision::CollisionChecker& checker) const {
  const model::Slot* slot = model::FindSlot(scene_, human.slot_label);
  if (slot == nullptr) return false;
  const Eigen::Vector3d slot_point = model::ToIsometry(slot->pose).translation();
  // The robot with the cube it carries, as the planner checks its placing goals; against the human alone:
  // a place pose touches the table and its neighbours by design (the planner exempts it).
  if (!sample.carried.id.empty() && !checker.Attach(sample.carried).ok()) return false;
  // The cubes left out of the measure (only the human's distance is read). Obstacles cannot be left out:
  // the carried cube touching the table face to face measures 0 to it (collision::internal::Distance).
  std::vector<std::string> cubes;
  for (const model::Object& o : scene_.objects) cubes.push_back(o.id);
  if (!checker.SetAllowedObjects(cubes).ok()) return false;
  // What the planner's validity check keeps from the human: the margin and the sweep allowance.
  const double margin = action::PickAndPlaceRequest{}.safety.padding_m();
  // The executive plans against the mannequin reaching for the task's slot from the person's stance of the
  // moment (the cell publishes it as the person steps along the table), its arm held back only from where
  // the robot then stands, which the estimate cannot know: so the full reach, from stances through the
  // task. Blocked when that touches a placing configuration for at least half of the task: an action
  // planned beside it fails more often than not, and the plan had better not overlap the two.
  constexpr int kInstants = 20;
  int blocked_instants = 0;
  for (int i = 0; i <= kInstants; ++i) {
    const model::HumanState stance = human.motion.ReachAt(human.motion.duration_s() * i / kInstants).base;
    if (!checker.SetHumanCapsules(action::HumanPosture(stance, action::ReachFor(stance, slot_point))).ok()) break;
    const bool touches = std::any_of(
        sample.place_goals.begin(), sample.place_goals.end(),
        [&](const std::vector<double>& q) { return checker.Distance(q, 2.0 * margin + 0.1).human.distance <= margin; });
    if (touches) ++blocked_instants;
  }
  const bool blocked = 2 * blocked_instants >= kInstants + 1;
  checker.Detach();
  (void)checker.SetAllowedObjects({});  // an empty list: cannot fail
  return blocked;
}

std::vector<ScheduledHumanTask> Estimator::HumanAtWork(std::mt19937_64& random,
                                                      const std::vector<const HumanTaskMotion*>& first,
                                                      const std::vector<const HumanTaskMotion*>& next,
                                                      double cover_s) const {
  const auto draw = [&](const std::vector<const HumanTaskMotion*>& pool) {
    return pool[std::uniform_int_distribution<size_t>(0, pool.size() - 1)(random)];
  };
  std::vector<ScheduledHumanTask> work;
  const HumanTaskMotion* under_way = draw(first.empty() ? next : first);
  const double share = std::uniform_real_distribution<double>(0.0, 1.0)(random);
  double start = (first.empty() ? share : -share) * under_way->duration_s();
  work.push_back({start, under_way});
  for (start += under_way->duration_s(); start < cover_s;) {
    const HumanTaskMotion* task = draw(next);
    work.push_back({start, task});
    start += task->duration_s();
  }
  return work;
}

void Estimator::PlayBesideTheHumanAtWork(size_t t, const std::vector<Interference>& synergy, SeparationMonitor& monitor) {
  std::set<const HumanTaskInput*> blocking;
  for (const Interference& entry : synergy) {
    if (entry.entry.blocking) blocking.insert(entry.human);
  }
  std::vector<const HumanTaskMotion*> first, next;
  for (const HumanTaskInput& human : human_tasks_) {
    if (human.task_id == robot_tasks_[t].task_id) continue;  // one task is never done by both
    next.push_back(&human.motion);
    if (!blocking.count(&human)) first.push_back(&human.motion);
  }
  for (int s = 0; s < options_.samples_per_task; ++s) {
    Sample& sample = samples_[t][static_cast<size_t>(s)];
    if (!sample.planned) continue;
    std::mt19937_64 random = RandomFor(options_.seed ^ 0xa7f0cULL, t, s);
    for (int draw = 0; draw < options_.at_work_draws_per_sample; ++draw) {
      if (next.empty()) {
        sample.at_work_s.push_back(sample.duration_s);
        continue;
      }
      const double limit = Limit(*sample.action);
      const std::vector<ScheduledHumanTask> work = HumanAtWork(random, first, next, limit);
      const double duration =
          MonitoredDuration(monitor, *sample.action, work, scene_.human, options_.human, options_.step_s, limit);
      // Held past the limit: a posture the monitor never lets the robot past, which the idle samples and
      // the synergy entries show already; no figure to average.
      if (std::isfinite(duration)) sample.at_work_s.push_back(duration);
    }
  }
}

std::vector<Interference> Estimator::SynergyOf(size_t t, SeparationMonitor& monitor,
                                               const std::vector<Box>& human_boxes) const {
  std::vector<Interference> entries;
  const Sample& first = samples_[t][0];
  if (!first.planned) return entries;
  const RobotTaskAction& action = *first.action;
  collision::CollisionChecker checker(world_, action::PickAndPlaceRequest{}.safety);
  const Box robot_box = SweptBox(action, ik_.kinematics(), model::ToIsometry(scene_.robot_base));
  for (size_t h = 0; h < human_tasks_.size(); ++h) {
    const HumanTaskInput& human = human_tasks_[h];
    if (human.task_id == action.task_id) continue;  // one task is never done by both
    // Apart by more than the slowdown distance all along: the monitor never slows the robot.
    if (robot_box.DistanceTo(human_boxes[h]) > monitor.options().slowdown_distance_m) continue;
    if (BlockedBy(first, human, checker)) {
      // The robot waits for the human's task to end before it can start: what the overlap costs, though
      // not part of the robot's duration once it starts.
      entries.push_back({{action.task_id, human.task_id, human.motion.duration_s(), /*blocking=*/true}, &human});
      continue;
    }
    const double together =
        MonitoredDuration(monitor, action, &human.motion, scene_.human, options_.human, options_.step_s, Limit(action));
    const double extra = std::isfinite(together) ? together - first.duration_s : Limit(action);
    if (extra >= options_.min_synergy_s) entries.push_back({{action.task_id, human.task_id, extra}, &human});
  }
  return entries;
}

absl::StatusOr<DurationEstimate> Estimator::Run(const model::ProcessModel& model, const EstimateProgress& progress) {
  const auto started = std::chrono::steady_clock::now();
  auto robot_tasks = RobotTasksOf(model, scene_);
  if (!robot_tasks.ok()) return robot_tasks.status();
  robot_tasks_ = *std::move(robot_tasks);
  human_tasks_ = HumanTasksOf(model, scene_, options_.human, options_.human_pace);
  absl::StatusOr<std::vector<std::vector<Interference>>> synergy = SampleEveryTask(progress);
  if (!synergy.ok()) return synergy.status();

  DurationEstimate estimate;
  for (size_t t = 0; t < robot_tasks_.size(); ++t) {
    RobotTaskEstimate task;
    task.task_id = robot_tasks_[t].task_id;
    for (const Sample& sample : samples_[t]) {
      if (sample.action) ++estimate.actions_planned;
      if (sample.planned) task.samples_s.push_back(sample.duration_s);
      task.at_work_samples_s.insert(task.at_work_samples_s.end(), sample.at_work_s.begin(), sample.at_work_s.end());
    }
    if (task.samples_s.empty()) {
      estimate.unplannable_tasks.push_back(task.task_id);
      continue;
    }
    SetTaskBound((*synergy)[t], options_, task);
    estimate.robot_tasks.push_back(std::move(task));
    for (Interference& entry : (*synergy)[t]) estimate.synergy.push_back(std::move(entry.entry));
  }
  estimate.computation_s = SecondsSince(started);
  return estimate;
}

absl::StatusOr<std::vector<std::vector<Interference>>> Estimator::SampleEveryTask(const EstimateProgress& progress) {
  const int threads = std::max(1, std::min(options_.threads, static_cast<int>(robot_tasks_.size())));
  // One monitor per thread: a checker holds the human's capsules it measures against.
  std::vector<SeparationMonitor> monitors;
  for (int i = 0; i < threads; ++i) {
    auto monitor = SeparationMonitor::Create(robot_, scene_, scene_.separation_monitoring);
    if (!monitor.ok()) return monitor.status();
    monitors.push_back(*std::move(monitor));
  }
  samples_.assign(robot_tasks_.size(), std::vector<Sample>(static_cast<size_t>(options_.samples_per_task)));
  const int n = static_cast<int>(robot_tasks_.size());
  // First samples from the stored configuration; later samples start where first samples end.
  ParallelFor(n, threads, termination_, [&](int t, int worker) {
    samples_[t][0] = PlanSample(t, 0, scene_.robot, {}, {}, monitors[worker]);
  });
  if (auto s = Stopped(termination_); !s.ok()) return s;
  std::mutex progress_mutex;
  int done = 0;  // guarded by progress_mutex, so that reports rise one by one
  std::vector<std::vector<Interference>> synergy(robot_tasks_.size());
  std::vector<Box> human_boxes;
  for (const HumanTaskInput& human : human_tasks_) human_boxes.push_back(SweptBox(human.motion));
  ParallelFor(n, threads, termination_, [&](int t, int worker) {
    synergy[t] = SynergyOf(t, monitors[worker], human_boxes);
    std::vector<std::string> interfering;  // the slots of the human tasks that slow this one
    for (const Interference& interference : synergy[t]) {
      if (!interference.entry.blocking) interfering.push_back(interference.human->slot_label);
    }
    for (int s = 1; s < options_.samples_per_task; ++s) {
      samples_[t][s] = PlanLaterSample(t, s, interfering, monitors[worker]);
      if (samples_[t][s].stopped) return;  // the estimate ends, and would throw the rest away
    }
    PlayBesideTheHumanAtWork(t, synergy[t], monitors[worker]);
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    if (progress) progress(done, n, robot_tasks_[t].task_id);
  });
  if (auto s = Stopped(termination_); !s.ok()) return s;
  return synergy;
}

}  // namespace

absl::Status ValidateDurationEstimateOptions(const DurationEstimateOptions& options) {
  const auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (options.samples_per_task < 1 || options.samples_per_task > 16) {
    return absl::InvalidArgumentError(StrCat("samples_per_task: ", options.samples_per_task, " is not in [1, 16]"));
  }
  if (options.threads < 1 || options.threads > 16) {
    return absl::InvalidArgumentError(StrCat("threads: ", options.threads, " is not in [1, 16]"));
  }
  if (!in(options.margin_fraction, 0.0, 1.0)) {
    return absl::InvalidArgumentError(StrCat("margin_fraction: ", options.margin_fraction, " is not in [0, 1]"));
  }
  if (!in(options.min_margin_s, 0.0, 60.0)) {
    return absl::InvalidArgumentError(StrCat("min_margin_s: ", options.min_margin_s, " is not in [0, 60] s"));
  }
  if (options.max_iterations_per_movement < 1 || options.max_iterations_per_movement > action::kMaxIterations) {
    return absl::InvalidArgumentError(StrCat("max_iterations_per_movement: ", options.max_iterations_per_movement,
                                             " is not in [1, ", action::kMaxIterations, "]"));
  }
  if (!(options.movement_budget_s > 0.0) || options.movement_budget_s > action::kMaxMovementBudgetS) {
    return absl::InvalidArgumentError(StrCat("movement_budget_s: ", options.movement_budget_s, " is not in (0, ",
                                             action::kMaxMovementBudgetS, "] s"));
  }
  if (!(options.step_s > 0.0 && options.step_s <= 1.0)) {
    return absl::InvalidArgumentError(StrCat("step_s: ", options.step_s, " is not in (0, 1] s"));
  }
  if (!in(options.human_pace, process::kMinHumanPace, process::kMaxHumanPace)) {
    return absl::InvalidArgumentError(StrCat("human_pace: ", options.human_pace, " is not in [", process::kMinHumanPace,
                                             ", ", process::kMaxHumanPace, "]"));
  }
  if (!in(options.at_work_sigmas, 0.0, 10.0)) {
    return absl::InvalidArgumentError(StrCat("at_work_sigmas: ", options.at_work_sigmas, " is not in [0, 10]"));
  }
  if (options.at_work_draws_per_sample < 1 || options.at_work_draws_per_sample > 8) {
    return absl::InvalidArgumentError(
        StrCat("at_work_draws_per_sample: ", options.at_work_draws_per_sample, " is not in [1, 8]"));
  }
  if (options.overlapped_human_tasks < 0 || options.overlapped_human_tasks > 8) {
    return absl::InvalidArgumentError(StrCat("overlapped_human_tasks: ", options.overlapped_human_tasks, " is not in [0, 8]"));
  }
  if (!in(options.min_synergy_s, 0.0, 60.0)) {
    return absl::InvalidArgumentError(StrCat("min_synergy_s: ", options.min_synergy_s, " is not in [0, 60] s"));
  }
  return absl::OkStatus();
}

namespace {

// FNV-1a over the bytes of each value in turn.
class Digest {
 public:
  Digest& Add(const void* data, size_t size) {
    hash_.Add(data, size);
    return *this;
  }
  Digest& Add(double v) { return Add(&v, sizeof v); }
  Digest& Add(std::int64_t v) { return Add(&v, sizeof v); }
  Digest& Add(const std::string& s) { return Add(static_cast<std::int64_t>(s.size())).Add(s.data(), s.size()); }
  Digest& Add(const model::Vector3& v) { return Add(v.x).Add(v.y).Add(v.z); }
  Digest& Add(const model::Pose& p) {
    return Add(p.position).Add(p.orientation.x).Add(p.orientation.y).Add(p.orientation.z).Add(p.orientation.w);
  }
  Digest& Add(const model::Tags& tags) {
    for (const auto& [key, value] : tags) Add(key).Add(value);
    return Add(static_cast<std::int64_t>(tags.size()));
  }
  std::string Hex() const {
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string out(16, '0');
    for (int i = 0; i < 16; ++i) out[static_cast<size_t>(15 - i)] = kDigits[(hash_.value() >> (4 * i)) & 0xf];
    return out;
  }

 private:
  Fnv1a hash_;
};

}  // namespace

std::string EstimateDigest(const model::Scene& scene, const robot::RobotModel& robot,
                           const DurationEstimateOptions& options) {
  Digest digest;
  // What an estimate holds: a stored one of an older form (one without its blocking pairs, or with pairs
  // found against a reach held back from the robot's stored configuration) is computed anew.
  constexpr std::int64_t kEstimateForm = 3;
  digest.Add(kEstimateForm);
  const auto add_pose = [&](const Eigen::Isometry3d& pose) { digest.Add(pose.matrix().data(), sizeof(double) * 16); };
  for (const robot::Joint& joint : robot.joints()) {
    digest.Add(joint.name).Add(static_cast<std::int64_t>(joint.type)).Add(joint.axis.data(), sizeof(double) * 3);
    add_pose(joint.origin);
    digest.Add(joint.limits.lower).Add(joint.limits.upper).Add(joint.limits.velocity);
  }
  for (const robot::Link& link : robot.links()) {
    digest.Add(link.name).Add(static_cast<std::int64_t>(link.body));
    add_pose(link.pose_in_body);
    for (const robot::CollisionPrimitive& primitive : link.collisions) {
      digest.Add(static_cast<std::int64_t>(primitive.shape.index()));
      std::visit([&](const auto& shape) { digest.Add(&shape, sizeof shape); }, primitive.shape);
      add_pose(primitive.pose);
    }
  }
  digest.Add(scene.robot_base).Add(scene.human.pose);
  const model::SeparationMonitoring& m = scene.separation_monitoring;
  digest.Add(m.protective_distance_m).Add(m.slowdown_distance_m).Add(m.reduced_speed_fraction);
  digest.Add(static_cast<std::int64_t>(scene.guarded));
  for (const model::Obstacle& obstacle : scene.obstacles) {
    digest.Add(obstacle.id).Add(obstacle.pose).Add(static_cast<std::int64_t>(obstacle.shape.index()));
    std::visit([&](const auto& shape) { digest.Add(&shape, sizeof shape); }, obstacle.shape);
  }
  for (const model::Object& object : scene.objects) {
    digest.Add(object.id).Add(object.pose).Add(object.size).Add(object.tags).Add(object.slot_label);
    digest.Add(static_cast<std::int64_t>(object.state)).Add(static_cast<std::int64_t>(object.kind));
  }
  for (const model::Slot& slot : scene.slots) digest.Add(slot.label).Add(slot.pose).Add(slot.required_tags);
  digest.Add(static_cast<std::int64_t>(options.samples_per_task)).Add(options.margin_fraction).Add(options.min_margin_s);
  digest.Add(options.max_iterations_per_movement).Add(options.movement_budget_s);
  digest.Add(static_cast<std::int64_t>(options.seed)).Add(options.step_s).Add(options.min_synergy_s);
  digest.Add(static_cast<std::int64_t>(options.overlapped_human_tasks));
  digest.Add(static_cast<std::int64_t>(options.at_work_draws_per_sample)).Add(options.at_work_sigmas);
  digest.Add(options.human_pace);
  return digest.Hex();
}

double MonitoredDuration(SeparationMonitor& monitor, const RobotTaskAction& robot, const HumanTaskMotion* human,
                         const model::HumanState& home, const HumanMotionOptions& human_options, double step_s,
                         double limit_s) {
  std::vector<ScheduledHumanTask> work;
  if (human) work.push_back({0.0, human});
  return MonitoredDuration(monitor, robot, work, home, human_options, step_s, limit_s);
}

double MonitoredDuration(SeparationMonitor& monitor, const RobotTaskAction& robot,
                         std::span<const ScheduledHumanTask> human, const model::HumanState& home,
                         const HumanMotionOptions& human_options, double step_s, double limit_s) {
  const HumanSnapshot idle = IdleHuman(home, human_options);
  std::vector<double> q = robot.start;
  double progress = 0.0;
  size_t current = 0;  // the first human task not ended yet
  for (double t = 0.0; t < limit_s; t += step_s) {
    if (progress + 1e-9 >= robot.playback.duration_s()) return t;
    const double human_t = t + step_s;
    while (current < human.size() && human_t >= human[current].start_s + human[current].motion->duration_s()) ++current;
    const bool working = current < human.size() && human_t >= human[current].start_s;
    const HumanSnapshot now =
        working ? human[current].motion->AtClearOf(human_t - human[current].start_s, monitor.checker(), q) : idle;
    MonitoredStep step = monitor.Step(robot.playback, progress, q, now.capsules, step_s);
    progress = step.progress_s;
    q = std::move(step.q);
  }
  return kInfinity;
}

absl::StatusOr<DurationEstimate> EstimateRobotDurations(const model::Scene& scene,
                                                        std::shared_ptr<const collision::CollisionWorld> world,
                                                        const robot::RobotModel& robot, const robot::InverseKinematics& ik,
                                                        const model::ProcessModel& model,
                                                        const DurationEstimateOptions& options,
                                                        const Termination& termination, const EstimateProgress& progress) {
  if (auto s = ValidateDurationEstimateOptions(options); !s.ok()) return s;
  Estimator estimator(scene, std::move(world), robot, ik, options, termination);
  return estimator.Run(model, progress);
}

absl::Status ApplyDurationEstimate(const DurationEstimate& estimate, model::ProcessModel& model) {
  const std::set<std::string> robots = WorkerIdsOf(model, model::WorkerKind::kRobot);
  std::map<std::string, const RobotTaskEstimate*> by_task;
  for (const RobotTaskEstimate& task : estimate.robot_tasks) by_task[task.task_id] = &task;
  const std::set<std::string> unplannable(estimate.unplannable_tasks.begin(), estimate.unplannable_tasks.end());
  model::ProcessModel estimated = model;
  for (model::Task& task : estimated.tasks) {
    const auto found = by_task.find(task.id);
    std::erase_if(task.durations, [&](const model::TaskDuration& d) { return robots.count(d.worker_id) && unplannable.count(task.id); });
    for (model::TaskDuration& duration : task.durations) {
      if (robots.count(duration.worker_id) && found != by_task.end()) {
        duration.nominal_s = found->second->nominal_s;
        duration.delta_s = found->second->delta_s;
      }
    }
    if (task.durations.empty()) {
      return absl::FailedPreconditionError(StrCat("task ", task.id, ": the robot's action cannot be planned in this cell ",
                                                  "and no other worker may do it"));
    }
  }
  estimated.synergy = estimate.synergy;
  model = std::move(estimated);
  return absl::OkStatus();
}

}  // namespace tandem::cell
