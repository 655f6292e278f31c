// Durations learned from execution refine the estimate where observed, and only there: the estimate is a
// prior worth a few samples.

#include "core/process/duration_history.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace tandem::process {
namespace {

using ::testing::HasSubstr;

model::ProcessModel TwoTasks() {
  model::ProcessModel m;
  m.workers = {{"robot", model::WorkerKind::kRobot, {}}, {"human", model::WorkerKind::kHuman, {}}};
  m.tasks = {{"a", {{"robot", 4.0, 0.4}, {"human", 6.0, 1.5}}}, {"b", {{"human", 5.0, 1.25}}}};
  m.targets = {{"all", {"a", "b"}}};
  return m;
}

// One robot task estimated at 10 s +- 1 s.
model::ProcessModel OneTask() {
  model::ProcessModel m;
  m.workers = {{"robot", model::WorkerKind::kRobot, {}}};
  m.tasks = {{"a", {{"robot", 10.0, 1.0}}}};
  m.targets = {{"all", {"a"}}};
  return m;
}

// The bound is a duration's: every sample inside it, and 0 <= delta <= nominal.
void ExpectBoundHolds(const model::TaskDuration& duration, const std::vector<double>& samples) {
  EXPECT_GE(duration.delta_s, 0.0);
  EXPECT_LE(duration.delta_s, duration.nominal_s);
  for (double sample : samples) {
    EXPECT_GE(sample, duration.min_s() - 1e-12) << sample;
    EXPECT_LE(sample, duration.nominal_s + duration.delta_s + 1e-12) << sample;
  }
}

void ExpectSameDurations(const model::ProcessModel& actual, const model::ProcessModel& expected) {
  ASSERT_EQ(actual.tasks.size(), expected.tasks.size());
  for (size_t t = 0; t < actual.tasks.size(); ++t) {
    ASSERT_EQ(actual.tasks[t].durations.size(), expected.tasks[t].durations.size());
    for (size_t d = 0; d < actual.tasks[t].durations.size(); ++d) {
      EXPECT_EQ(actual.tasks[t].durations[d].nominal_s, expected.tasks[t].durations[d].nominal_s);
      EXPECT_EQ(actual.tasks[t].durations[d].delta_s, expected.tasks[t].durations[d].delta_s);
    }
  }
}

TEST(DurationHistory, NoSampleLeavesTheModelAsItWas) {
  model::ProcessModel m = TwoTasks();
  ASSERT_TRUE(ApplyDurationHistory({}, m).ok());
  ExpectSameDurations(m, TwoTasks());
  ASSERT_TRUE(ApplyDurationHistory({{{"human", "a"}, {}}}, m).ok());
  ExpectSameDurations(m, TwoTasks());
}

TEST(DurationHistory, OneSampleMovesTheNominalPartWayAndTheBoundKeepsThePriors) {
  model::ProcessModel m = OneTask();
  // Worth 3 samples, the estimate 10 s and one sample of 14 s make (3 * 10 + 14) / 4 = 11 s.
  ASSERT_TRUE(ApplyDurationHistory({{{"robot", "a"}, {14.0}}}, m).ok());
  const model::TaskDuration& duration = m.tasks[0].durations[0];
  EXPECT_DOUBLE_EQ(duration.nominal_s, 11.0);
  EXPECT_DOUBLE_EQ(duration.delta_s, 3.0);  // reaching the sample: [8, 14]
  ExpectBoundHolds(duration, {14.0, 9.0, 11.0});  // the sample and the prior's [9, 11]
}

TEST(DurationHistory, ManySamplesMakeTheEstimateTheirs) {
  std::vector<double> samples;
  for (int i = 0; i < 200; ++i) samples.push_back(i % 2 == 0 ? 13.5 : 14.5);  // 14 s +- 0.5 s
  model::ProcessModel m = OneTask();
  ASSERT_TRUE(ApplyDurationHistory({{{"robot", "a"}, samples}}, m).ok());
  const model::TaskDuration& duration = m.tasks[0].durations[0];
  EXPECT_NEAR(duration.nominal_s, 14.0, 0.1);
  EXPECT_NEAR(duration.delta_s, 0.5, 0.1);  // the prior's 1 s is all but gone
  ExpectBoundHolds(duration, samples);
}

TEST(DurationHistory, SeveralSamplesShareTheSayWithTheEstimate) {
  model::ProcessModel m = TwoTasks();
  const std::vector<double> samples = {7.0, 9.0, 8.0};
  ASSERT_TRUE(ApplyDurationHistory({{{"human", "a"}, samples}}, m).ok());
  // (3 * 6 + 24) / 6 = 7; the bound reaches the sample 9: max(2, (1 + 1.5) / 2 + 1 / 2) = 2.
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[1].nominal_s, 7.0);
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[1].delta_s, 2.0);
  ExpectBoundHolds(m.tasks[0].durations[1], samples);
  // A worker never observed keeps its estimate.
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[0].nominal_s, 4.0);
}

TEST(DurationHistory, WithoutPriorWeightTheSamplesReplaceTheEstimate) {
  model::ProcessModel m = TwoTasks();
  ASSERT_TRUE(ApplyDurationHistory({{{"human", "a"}, {7.0, 9.0, 8.0}}}, m, {.prior_weight = 0.0}).ok());
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[1].nominal_s, 8.0);
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[1].delta_s, 1.0);
}

TEST(DurationHistory, AnUnobservedTaskIsScaledByItsWorkersCalibration) {
  model::ProcessModel m = TwoTasks();
  m.tasks.push_back({"c", {{"human", 10.0, 2.0}}});
  m.targets[0].task_ids.push_back("c");
  // Human: a took 8/6 of its estimate, b 6/5: the median of the two ratios is 4/3 (the upper middle),
  // shrunk with the estimate's 3 ratios of 1: (3 + 2 * 4/3) / (3 + 2) = 17/15.
  const DurationHistory history = {{{"human", "a"}, {8.0}}, {{"human", "b"}, {6.0}}};
  ASSERT_TRUE(ApplyDurationHistory(history, m).ok());
  EXPECT_DOUBLE_EQ(WorkerCalibration(history, TwoTasks()).value().at("human"), 17.0 / 15.0);
  EXPECT_DOUBLE_EQ(m.tasks[2].durations[0].nominal_s, 10.0 * 17.0 / 15.0);
  // Its bound scaled too, then widened to the human's reach: a's sample 8 is 1.5 from a's nominal
  // (3 * 6 + 8) / 4 = 6.5, 3/13 of it (b's is 0.75 of 5.25, less).
  EXPECT_DOUBLE_EQ(m.tasks[2].durations[0].delta_s, std::max(2.0 * 17.0 / 15.0, 3.0 / 13.0 * 10.0 * 17.0 / 15.0));
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[0].nominal_s, 4.0);  // the robot: no observation, no calibration
}

TEST(DurationHistory, OneOddTaskDoesNotRescaleTheWholeWorker) {
  model::ProcessModel m = TwoTasks();
  // a took twice its estimate once: b, unobserved, grows by (3 + 2) / 4 = 1.25, not by 2.
  ASSERT_TRUE(ApplyDurationHistory({{{"human", "a"}, {12.0}}}, m).ok());
  EXPECT_DOUBLE_EQ(m.tasks[1].durations[0].nominal_s, 5.0 * 1.25);
  // Its bound, 1.25 * 1.25 scaled, widens to the human's reach: 12 is 4.5 from a's nominal 7.5, 0.6 of it.
  EXPECT_DOUBLE_EQ(m.tasks[1].durations[0].delta_s, 0.6 * 5.0 * 1.25);
  ExpectBoundHolds(m.tasks[0].durations[1], {12.0});
}

// A worker's deviations belong to the cell (the robot slowed beside the person): a task whose few samples
// agree keeps a bound as wide, relative to its nominal, as the worker's widest; another worker's are its own.
TEST(DurationHistory, EveryDurationOfAWorkerHoldsTheWorkersWidestRelativeReach) {
  model::ProcessModel m;
  m.workers = {{"robot", model::WorkerKind::kRobot, {}}, {"human", model::WorkerKind::kHuman, {}}};
  m.tasks = {{"a", {{"robot", 10.0, 0.1}}}, {"b", {{"robot", 5.0, 0.1}}}, {"c", {{"human", 8.0, 0.2}}}};
  m.targets = {{"all", {"a", "b", "c"}}};
  // a: all at 10, nominal 10; b: once slowed to 9, nominal (3 * 5 + 5 + 5 + 9) / 6 = 5.667.
  const DurationHistory history = {
      {{"robot", "a"}, {10.0, 10.0, 10.0}}, {{"robot", "b"}, {5.0, 5.0, 9.0}}, {{"human", "c"}, {8.0, 8.0, 8.0}}};
  ASSERT_TRUE(ApplyDurationHistory(history, m).ok());
  const model::TaskDuration& a = m.tasks[0].durations[0];
  const model::TaskDuration& b = m.tasks[1].durations[0];
  const model::TaskDuration& c = m.tasks[2].durations[0];
  const double reach = (9.0 - b.nominal_s) / b.nominal_s;
  EXPECT_DOUBLE_EQ(b.delta_s, reach * b.nominal_s);
  EXPECT_DOUBLE_EQ(a.nominal_s, 10.0);
  EXPECT_DOUBLE_EQ(a.delta_s, reach * 10.0);
  // The same slowdown on a, as long relative to it, is inside its bound.
  EXPECT_LE(10.0 * (1.0 + reach), a.max_s() + 1e-9);
  ExpectBoundHolds(b, {5.0, 5.0, 9.0});
  // The human's samples agree: its bound is the prior's share of it only.
  EXPECT_LT(c.delta_s, 0.2);
}

TEST(DurationHistory, TheSpreadNeverExceedsTheNominalAndUnusableSamplesAreIgnored) {
  model::ProcessModel m = TwoTasks();
  ASSERT_TRUE(ApplyDurationHistory({{{"human", "b"}, {0.5, 10.0, 0.5, 0.5}}, {{"robot", "a"}, {0.0}}}, m).ok());
  EXPECT_LE(m.tasks[1].durations[0].delta_s, m.tasks[1].durations[0].nominal_s);
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[0].nominal_s, 4.0);
}

TEST(DurationHistory, APriorWeightBelowZeroOrNotFiniteIsRefusedAndChangesNothing) {
  for (const double weight : {-1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    SCOPED_TRACE(weight);
    model::ProcessModel m = TwoTasks();
    const DurationHistory history = {{{"human", "a"}, {8.0}}};
    const absl::Status status = ApplyDurationHistory(history, m, {.prior_weight = weight});
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(status.message()), HasSubstr("prior_weight: "));
    ExpectSameDurations(m, TwoTasks());
    EXPECT_EQ(WorkerCalibration(history, m, {.prior_weight = weight}).status().code(),
              absl::StatusCode::kInvalidArgument);
  }
  model::ProcessModel m = TwoTasks();
  EXPECT_THAT(std::string(ApplyDurationHistory({}, m, {.prior_weight = -1.0}).message()),
              HasSubstr("prior_weight: -1 must be finite and >= 0"));
}

TEST(HumanPace, OneWithoutObservationsOfAHuman) {
  EXPECT_EQ(HumanPace({}, TwoTasks()).value(), 1.0);
  // The robot's observations say nothing of the person's pace.
  EXPECT_EQ(HumanPace({{{"robot", "a"}, {8.0, 8.0, 8.0}}}, TwoTasks()).value(), 1.0);
}

TEST(HumanPace, TheMedianRatioShrunkByTheSamplesBehindItInSteps) {
  // a took 15/6 = 2.5 of its estimate in 6 samples, b 10/5 = 2 in 4: the median of the two ratios is 2.5
  // (the upper middle), shrunk with 3 samples of 1 against the 10 samples: (3 + 10 * 2.5) / 13 = 2.154,
  // in steps of 0.05: 2.15.
  const DurationHistory history = {{{"human", "a"}, {14.0, 16.0, 15.0, 15.0, 14.0, 16.0}},
                                   {{"human", "b"}, {10.0, 10.0, 10.0, 10.0}}};
  EXPECT_NEAR(HumanPace(history, TwoTasks()).value(), 2.15, 1e-9);
  // Many more samples make the median the pace: (3 + 304 * 2.5) / 307 = 2.485, in steps 2.5.
  DurationHistory many = history;
  many[{"human", "a"}].assign(300, 15.0);
  EXPECT_NEAR(HumanPace(many, TwoTasks()).value(), 2.5, 1e-9);
}

TEST(HumanPace, ClampedToItsRangeAndBadOptionsRefused) {
  EXPECT_EQ(HumanPace({{{"human", "b"}, std::vector<double>(100, 100.0)}}, TwoTasks()).value(), kMaxHumanPace);
  EXPECT_EQ(HumanPace({{{"human", "b"}, std::vector<double>(100, 0.1)}}, TwoTasks()).value(), kMinHumanPace);
  const auto refused = HumanPace({{{"human", "b"}, {6.0}}}, TwoTasks(), {.prior_weight = -1.0});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("prior_weight: "));
}

}  // namespace
}  // namespace tandem::process
