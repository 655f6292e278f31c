// The robot's durations and interference estimated by planning (core/cell/duration_estimate): seeded and
// capped, so every figure repeats; bounds that contain what was sampled; errors that name the task.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>

#include "core/action/pick_and_place.h"
#include "core/cell/duration_estimate.h"
#include "core/cell/human_motion.h"
#include "core/collision/collision_world.h"
#include "core/model/eigen_pose.h"
#include "core/process/mosaic_model.h"
#include "core/robot/inverse_kinematics.h"
#include "tests/common/cancel_at_poll.h"
#include "tests/core/collision/test_cell.h"

namespace tandem::cell {
namespace {

using ::testing::HasSubstr;

struct Mosaic {
  explicit Mosaic(const std::string& name)
      : scene(collision::testing::ShippedScene(name)),
        world(*collision::CollisionWorld::Create(collision::testing::Robot(), scene, collision::testing::SampledAcm())),
        ik(collision::testing::Robot()) {
    process::MosaicModelOptions options;
    options.robot_duration = [](const model::Object&, const model::Slot&) { return 4.0; };
    options.human_duration = process::HumanReachDuration(scene.human);
    model = *process::BuildMosaicModel(scene, options);
  }
  absl::StatusOr<DurationEstimate> Estimate(const DurationEstimateOptions& options, const Termination& termination = {}) const {
    return EstimateRobotDurations(scene, world, collision::testing::Robot(), ik, model, options, termination);
  }
  model::Scene scene;
  std::shared_ptr<const collision::CollisionWorld> world;
  robot::InverseKinematics ik;
  model::ProcessModel model;
};

// Capped searches with a budget no movement reaches: the cap ends each one, so a seed repeats exactly.
DurationEstimateOptions Capped(std::uint64_t seed = 1) {
  DurationEstimateOptions options;
  options.samples_per_task = 3;
  options.max_iterations_per_movement = 300;
  options.movement_budget_s = 60.0;
  options.seed = seed;
  return options;
}

const Mosaic& Nine() {
  static const Mosaic* mosaic = new Mosaic("mosaic-9");
  return *mosaic;
}

TEST(DurationEstimate, BoundsContainEverySampleWithTheMarginAndTheWorstInterference) {
  const Mosaic& mosaic = Nine();
  const DurationEstimateOptions options = Capped();
  auto estimate = mosaic.Estimate(options);
  ASSERT_TRUE(estimate.ok()) << estimate.status();
  EXPECT_TRUE(estimate->unplannable_tasks.empty());
  int robot_tasks = 0;
  for (const model::Task& task : mosaic.model.tasks) {
    robot_tasks += std::any_of(task.durations.begin(), task.durations.end(), [](const auto& d) { return d.worker_id == "robot"; });
  }
  ASSERT_EQ(static_cast<int>(estimate->robot_tasks.size()), robot_tasks);
  int slowed_at_work = 0;  // robot tasks the human at work slows on average
  int planned = 0;         // samples planned
  for (const RobotTaskEstimate& task : estimate->robot_tasks) {
    // A sample planned around a reaching mannequin, on a quarter of the cap, may find no path.
    ASSERT_GE(task.samples_s.size(), 2u) << task.task_id;
    ASSERT_LE(task.samples_s.size(), 3u) << task.task_id;
    planned += static_cast<int>(task.samples_s.size());
    const auto [shortest, longest] = std::minmax_element(task.samples_s.begin(), task.samples_s.end());
    EXPECT_GT(*shortest, 1.0) << task.task_id << ": a pick-and-place with four gripper commands takes time";
    ASSERT_EQ(task.at_work_samples_s.size(), task.samples_s.size() * options.at_work_draws_per_sample) << task.task_id;
    const double longest_at_work = *std::max_element(task.at_work_samples_s.begin(), task.at_work_samples_s.end());
    EXPECT_LE(task.nominal_s - task.delta_s, *shortest - options.min_margin_s + 1e-9) << task.task_id;
    EXPECT_GE(task.nominal_s + task.delta_s,
              *longest + options.min_margin_s + options.overlapped_human_tasks * task.worst_interference_s - 1e-9)
        << task.task_id;
    EXPECT_GE(task.nominal_s + task.delta_s, longest_at_work + options.min_margin_s - 1e-9) << task.task_id;
    const double mean = std::accumulate(task.samples_s.begin(), task.samples_s.end(), 0.0) /
                        static_cast<double>(task.samples_s.size());
    const double mean_at_work = std::accumulate(task.at_work_samples_s.begin(), task.at_work_samples_s.end(), 0.0) /
                                static_cast<double>(task.at_work_samples_s.size());
    double variance = 0.0;
    for (double d : task.at_work_samples_s) {
      variance += (d - mean_at_work) * (d - mean_at_work) / static_cast<double>(task.at_work_samples_s.size());
    }
    EXPECT_GE(task.nominal_s + task.delta_s,
              mean_at_work + options.at_work_sigmas * std::sqrt(variance) + options.min_margin_s - 1e-9)
        << task.task_id << ": the tail at work";
    // The plan expects the robot beside the human at work.
    EXPECT_NEAR(task.nominal_s, std::max(mean, mean_at_work), 1e-9) << task.task_id;
    EXPECT_NEAR(task.nominal_s, mean + task.expected_interference_s, 1e-9) << task.task_id;
    EXPECT_GE(task.nominal_s - task.delta_s, 0.0) << task.task_id;
    slowed_at_work += mean_at_work > mean + options.min_synergy_s;
  }
  EXPECT_GT(slowed_at_work, 0) << "the human at work beside the robot slows none of its tasks";
  for (const model::SynergyEntry& entry : estimate->synergy) {
    EXPECT_GE(entry.extra_s, options.min_synergy_s);
    EXPECT_NE(entry.robot_task_id, entry.human_task_id);
  }
  EXPECT_EQ(estimate->actions_planned, planned);
  EXPECT_GT(planned, 2 * robot_tasks) << "most samples are planned";
}

// Every human task beside which the executive's online planner finds no action for a robot task is found
// blocking it: its synergy entry is marked blocking (plans never overlap the two), at the cost of the
// human task's whole duration (the robot's wait). The judgement
// errs on the side of blocking (it checks the placing goals of one sample); a block it missed once kept a
// robot waiting a whole human task that its plan had put beside it. (Blocking was never found while the
// obstacles were among the checker's allowed objects, which refuses them: every scene has a table.)
TEST(DurationEstimate, EveryHumanTaskBesideWhichTheActionCannotBePlannedIsFoundBlocking) {
  static const Mosaic* four = new Mosaic("mosaic-4");
  const Mosaic& mosaic = *four;
  auto estimate = mosaic.Estimate(Capped());
  ASSERT_TRUE(estimate.ok()) << estimate.status();
  std::map<std::string, double> human_nominal;
  for (const model::Task& task : mosaic.model.tasks) {
    for (const model::TaskDuration& d : task.durations) {
      if (d.worker_id == "human") human_nominal[task.id] = d.nominal_s;
    }
  }
  const auto slot_of = [](const std::string& task) { return task.substr(std::string("PickPlace_").size()); };
  int cannot_plan = 0;
  for (const RobotTaskEstimate& task : estimate->robot_tasks) {
    int waits = 0;
    for (const model::SynergyEntry& entry : estimate->synergy) {
      if (entry.robot_task_id != task.task_id || !entry.blocking) continue;
      ++waits;
      EXPECT_GE(entry.extra_s, human_nominal.at(entry.human_task_id) - 1e-6)
          << task.task_id << ": a blocking entry's cost is the human task's duration";
    }
    EXPECT_EQ(waits, task.blocking_human_tasks) << task.task_id;
    for (const auto& [human_task, nominal] : human_nominal) {
      if (human_task == task.task_id) continue;
      action::PickAndPlaceRequest request;
      for (const model::Slot& slot : mosaic.scene.slots) {
        if (slot.label == slot_of(task.task_id)) request.object.tags = slot.required_tags;
      }
      request.slot_label = slot_of(task.task_id);
      request.human = {false, slot_of(human_task)};
      request.max_iterations = 300;
      request.movement_budget_s = 60.0;
      if (action::PlanPickAndPlace(mosaic.scene, mosaic.world, mosaic.ik, request, nullptr, {}).ok()) continue;
      ++cannot_plan;
      const bool found =
          std::any_of(estimate->synergy.begin(), estimate->synergy.end(),
                      [&, &human_task = human_task](const model::SynergyEntry& e) {
                        return e.robot_task_id == task.task_id && e.human_task_id == human_task && e.blocking;
                      });
      EXPECT_TRUE(found) << task.task_id << " cannot be planned beside " << human_task << ", which is not found blocking";
    }
  }
  EXPECT_GT(cannot_plan, 0) << "mosaic-4 has robot places that a human reach blocks";
}

// The executive plans a robot action against the person reaching for their task's slot from wherever the
// cell last published them standing, and the person steps along the table through a task. A human task
// beside which that fails from most of its stances is one the plan must not overlap.
TEST(DurationEstimate, AHumanTaskFromMostOfWhoseStancesTheActionCannotBePlannedIsFoundBlocking) {
  const Mosaic& mosaic = Nine();
  auto estimate = mosaic.Estimate(Capped());
  ASSERT_TRUE(estimate.ok()) << estimate.status();
  const auto slot_of = [](const std::string& task) { return task.substr(std::string("PickPlace_").size()); };
  const auto blocking = [&](const std::string& robot_task, const std::string& human_task) {
    return std::any_of(estimate->synergy.begin(), estimate->synergy.end(), [&](const model::SynergyEntry& e) {
      return e.robot_task_id == robot_task && e.human_task_id == human_task && e.blocking;
    });
  };
  // The robot's third-column places, beside the person's tasks on the far row: the person's reach for
  // C2 blocks B3 only once they have stepped towards C2.
  int blocked_only_once_stepped = 0;
  for (const std::string robot_task : {"PickPlace_A3", "PickPlace_B3"}) {
    for (const std::string human_task : {"PickPlace_C1", "PickPlace_C2", "PickPlace_C3"}) {
      const model::Slot& slot = *model::FindSlot(mosaic.scene, slot_of(human_task));
      std::vector<const model::Object*> cubes;
      for (const model::Object& o : mosaic.scene.objects) {
        if (o.state == model::ObjectState::kFree && model::HasAllTags(o.tags, slot.required_tags)) cubes.push_back(&o);
      }
      const model::Object& cube = *CubeTheHumanTakes(cubes, mosaic.scene.human);
      const HumanTaskMotion motion(mosaic.scene.human, model::ToIsometry(cube.pose).translation(),
                                   model::ToIsometry(slot.pose).translation(), 20.0);
      constexpr int kInstants = 10;
      int failed = 0;
      bool failed_at_home = false;
      for (int i = 0; i <= kInstants; ++i) {
        model::Scene scene = mosaic.scene;
        scene.human = motion.ReachAt(motion.duration_s() * i / kInstants).base;
        action::PickAndPlaceRequest request;
        request.object.tags = model::FindSlot(mosaic.scene, slot_of(robot_task))->required_tags;
        request.slot_label = slot_of(robot_task);
        request.human = {false, slot.label};
        request.max_iterations = 300;
        request.movement_budget_s = 60.0;
        if (action::PlanPickAndPlace(scene, mosaic.world, mosaic.ik, request, nullptr, {}).ok()) continue;
        ++failed;
        if (i == 0) failed_at_home = true;
      }
      if (2 * failed > kInstants + 1) {
        EXPECT_TRUE(blocking(robot_task, human_task))
            << robot_task << " cannot be planned from " << failed << " of " << kInstants + 1 << " stances of "
            << human_task << ", which is not found blocking";
        if (!failed_at_home) ++blocked_only_once_stepped;
      }
    }
  }
  EXPECT_GT(blocked_only_once_stepped, 0) << "a pair that blocks only once the person has stepped";
}

TEST(DurationEstimate, RepeatsForASeedWhateverTheThreadsAndVariesWithIt) {
  const Mosaic& mosaic = Nine();
  DurationEstimateOptions one_thread = Capped(7);
  one_thread.threads = 1;
  auto first = mosaic.Estimate(Capped(7));
  auto second = mosaic.Estimate(one_thread);
  auto other = mosaic.Estimate(Capped(8));
  ASSERT_TRUE(first.ok() && second.ok() && other.ok());
  ASSERT_EQ(first->robot_tasks.size(), second->robot_tasks.size());
  bool differs = false;
  for (size_t t = 0; t < first->robot_tasks.size(); ++t) {
    EXPECT_EQ(first->robot_tasks[t].samples_s, second->robot_tasks[t].samples_s) << first->robot_tasks[t].task_id;
    differs = differs || first->robot_tasks[t].samples_s != other->robot_tasks[t].samples_s;
  }
  ASSERT_EQ(first->synergy.size(), second->synergy.size());
  for (size_t i = 0; i < first->synergy.size(); ++i) EXPECT_EQ(first->synergy[i].extra_s, second->synergy[i].extra_s);
  EXPECT_TRUE(differs) << "another seed samples other starts and supplies";
}

TEST(DurationEstimate, StopsAtTheDeadlineOrACancellationWithNothingHalfMade) {
  const Mosaic& mosaic = Nine();
  Termination cancelled;
  cancelled.cancelled = [] { return true; };
  EXPECT_EQ(mosaic.Estimate(Capped(), cancelled).status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(mosaic.Estimate(Capped(), Termination::After(0.0)).status().code(), absl::StatusCode::kDeadlineExceeded);
  // Cancelled at a quarter of its polls (first samples) or three quarters (later samples), it stops at that
  // poll: after it only the worker's loop and the verdict (cancelled or out of time) look again, and do no
  // work. On one thread, so that the polls count one worker's work.
  DurationEstimateOptions one_thread = Capped();
  one_thread.threads = 1;
  tandem::testing::CancelAtPoll never;
  Termination counted;
  counted.cancelled = never.Callback();
  ASSERT_TRUE(mosaic.Estimate(one_thread, counted).ok());
  ASSERT_GT(never.polls(), 4) << "an estimate polls as it works";
  for (const std::int64_t at : {never.polls() / 4, 3 * never.polls() / 4}) {
    tandem::testing::CancelAtPoll cancel(at);
    Termination termination;
    termination.cancelled = cancel.Callback();
    EXPECT_EQ(mosaic.Estimate(one_thread, termination).status().code(), absl::StatusCode::kCancelled) << at;
    EXPECT_LE(cancel.polls(), at + 2) << "polled on after it saw the cancellation at " << at;
  }
}

// What an estimate is kept under: the scene's content and the cell's robot, not the robot's stored pose.
TEST(DurationEstimate, ItsDigestChangesWithACubeMovedOrAnotherRobotAndNotWithWhereTheRobotStands) {
  const Mosaic& mosaic = Nine();
  const robot::RobotModel& robot = collision::testing::Robot();
  const DurationEstimateOptions options = Capped();
  const std::string digest = EstimateDigest(mosaic.scene, robot, options);
  EXPECT_EQ(EstimateDigest(mosaic.scene, robot, options), digest);
  model::Scene stood = mosaic.scene;
  stood.robot.positions[0] += 0.1;
  EXPECT_EQ(EstimateDigest(stood, robot, options), digest);
  model::Scene moved = mosaic.scene;
  moved.objects[0].pose.position.x += 0.01;
  EXPECT_NE(EstimateDigest(moved, robot, options), digest);
  std::ifstream file(collision::testing::SourcePath("data/robot/ur5_track.urdf"));
  std::stringstream urdf;
  urdf << file.rdbuf();
  std::string slower = urdf.str();
  const std::string track_speed = R"(velocity="0.5")";
  ASSERT_NE(slower.find(track_speed), std::string::npos);
  slower.replace(slower.find(track_speed), track_speed.size(), R"(velocity="0.25")");
  auto slower_robot = robot::RobotModel::FromUrdfString(slower, robot::ChainSpec{});
  ASSERT_TRUE(slower_robot.ok()) << slower_robot.status();
  EXPECT_NE(EstimateDigest(mosaic.scene, *slower_robot, options), digest) << "a slower track is another cell";
  DurationEstimateOptions more = options;
  more.at_work_draws_per_sample = 3;
  EXPECT_NE(EstimateDigest(mosaic.scene, robot, more), digest);
}

// The person's pace (process::HumanPace) is played: each human task's motion takes that multiple of its
// nominal duration, so a robot task that must wait for one waits that much longer; an estimate at one pace
// is kept apart from another's.
TEST(DurationEstimate, PlaysThePersonAtTheirPaceAndKeepsEachPaceApart) {
  static const Mosaic* four = new Mosaic("mosaic-4");
  const Mosaic& mosaic = *four;
  DurationEstimateOptions slower = Capped();
  slower.human_pace = 2.5;
  EXPECT_NE(EstimateDigest(mosaic.scene, collision::testing::Robot(), slower),
            EstimateDigest(mosaic.scene, collision::testing::Robot(), Capped()));
  auto estimate = mosaic.Estimate(slower);
  ASSERT_TRUE(estimate.ok()) << estimate.status();
  std::map<std::string, double> human_nominal;
  for (const model::Task& task : mosaic.model.tasks) {
    for (const model::TaskDuration& d : task.durations) {
      if (d.worker_id == "human") human_nominal[task.id] = d.nominal_s;
    }
  }
  int blocking = 0;
  for (const model::SynergyEntry& entry : estimate->synergy) {
    if (!entry.blocking) continue;
    ++blocking;
    EXPECT_GE(entry.extra_s, 2.5 * human_nominal.at(entry.human_task_id) - 1e-6)
        << entry.robot_task_id << " waits for " << entry.human_task_id << " at the person's pace";
  }
  EXPECT_GT(blocking, 0) << "mosaic-4 has robot places that a human reach blocks";
  for (const double pace : {0.2, 4.5, std::nan("")}) {
    DurationEstimateOptions refused = Capped();
    refused.human_pace = pace;
    const absl::Status status = mosaic.Estimate(refused).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << pace;
    EXPECT_THAT(std::string(status.message()), HasSubstr("human_pace: ")) << pace;
  }
}

TEST(DurationEstimate, RefusesBadOptionsAndARobotTaskThatIsNoPickAndPlaceNamingThem) {
  const Mosaic& mosaic = Nine();
  DurationEstimateOptions options = Capped();
  options.samples_per_task = 0;
  auto refused = mosaic.Estimate(options);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("samples_per_task: 0"));
  options = Capped();
  options.at_work_draws_per_sample = 9;
  EXPECT_THAT(std::string(mosaic.Estimate(options).status().message()), HasSubstr("at_work_draws_per_sample: 9"));
  options = Capped();
  options.at_work_sigmas = -1.0;
  EXPECT_THAT(std::string(mosaic.Estimate(options).status().message()), HasSubstr("at_work_sigmas: -1"));
  model::ProcessModel model = mosaic.model;
  model.tasks.push_back({"Weld_1", {{"robot", 3.0, 0.3}}});
  auto unknown = EstimateRobotDurations(mosaic.scene, mosaic.world, collision::testing::Robot(), mosaic.ik, model, Capped(), {});
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(unknown.status().message()), HasSubstr("Weld_1"));
}

TEST(DurationEstimate, AppliedItReplacesTheRobotsDurationsAndTheSynergyOrNamesATaskNobodyIsLeftFor) {
  model::ProcessModel model;
  model.workers = {{"robot", model::WorkerKind::kRobot, {}}, {"human", model::WorkerKind::kHuman, {}}};
  model.tasks = {{"PickPlace_A1", {{"robot", 4.0, 0.4}, {"human", 6.0, 1.5}}}, {"PickPlace_A2", {{"robot", 4.0, 0.4}}}};
  DurationEstimate estimate;
  estimate.robot_tasks = {{"PickPlace_A1", {5.0, 6.0}, {}, 5.5, 1.0, 0.2}, {"PickPlace_A2", {7.0}, {}, 7.0, 0.5, 0.0}};
  estimate.synergy = {{"PickPlace_A1", "PickPlace_A2", 0.4}};
  ASSERT_TRUE(ApplyDurationEstimate(estimate, model).ok());
  EXPECT_EQ(model.tasks[0].durations[0].nominal_s, 5.5);
  EXPECT_EQ(model.tasks[0].durations[0].delta_s, 1.0);
  EXPECT_EQ(model.tasks[0].durations[1].nominal_s, 6.0) << "the human's duration stays";
  EXPECT_EQ(model.tasks[1].durations[0].nominal_s, 7.0);
  ASSERT_EQ(model.synergy.size(), 1u);

  estimate.unplannable_tasks = {"PickPlace_A2"};
  const model::ProcessModel before = model;
  const absl::Status status = ApplyDurationEstimate(estimate, model);
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(status.message()), HasSubstr("PickPlace_A2"));
  EXPECT_EQ(model.tasks.size(), before.tasks.size());
  EXPECT_EQ(model.tasks[1].durations.size(), 1u) << "unchanged on failure";
}

}  // namespace
}  // namespace tandem::cell
