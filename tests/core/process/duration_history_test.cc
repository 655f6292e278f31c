// Durations learned from execution replace the estimate where observed, and only there.

#include "core/process/duration_history.h"

#include <gtest/gtest.h>

namespace tandem::process {
namespace {

model::ProcessModel TwoTasks() {
  model::ProcessModel m;
  m.workers = {{"robot", model::WorkerKind::kRobot, {}}, {"human", model::WorkerKind::kHuman, {}}};
  m.tasks = {{"a", {{"robot", 4.0, 0.4}, {"human", 6.0, 1.5}}}, {"b", {{"human", 5.0, 1.25}}}};
  m.targets = {{"all", {"a", "b"}}};
  return m;
}

TEST(DurationHistory, TheMeanAndTheLargestDeviationOfSeveralSamples) {
  model::ProcessModel m = TwoTasks();
  ApplyDurationHistory({{{"human", "a"}, {7.0, 9.0, 8.0}}}, m);
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[1].nominal_s, 8.0);
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[1].delta_s, 1.0);
  // A worker never observed keeps its estimate.
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[0].nominal_s, 4.0);
}

TEST(DurationHistory, AnUnobservedTaskIsScaledByItsWorkersCalibration) {
  model::ProcessModel m = TwoTasks();
  m.tasks.push_back({"c", {{"human", 10.0, 2.0}}});
  m.targets[0].task_ids.push_back("c");
  // Human: a took 8/6 of its estimate, b 6/5: the median of the two ratios is 4/3 (the upper middle).
  ApplyDurationHistory({{{"human", "a"}, {8.0}}, {{"human", "b"}, {6.0}}}, m);
  EXPECT_DOUBLE_EQ(WorkerCalibration({{{"human", "a"}, {8.0}}, {{"human", "b"}, {6.0}}}, TwoTasks()).at("human"), 8.0 / 6.0);
  EXPECT_DOUBLE_EQ(m.tasks[2].durations[0].nominal_s, 10.0 * 8.0 / 6.0);
  EXPECT_DOUBLE_EQ(m.tasks[2].durations[0].delta_s, 2.0 * 8.0 / 6.0);
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[0].nominal_s, 4.0);  // the robot: no observation, no calibration
}

TEST(DurationHistory, OneSampleKeepsTheEstimatesRelativeSpread) {
  model::ProcessModel m = TwoTasks();
  ApplyDurationHistory({{{"robot", "a"}, {5.0}}}, m);
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[0].nominal_s, 5.0);
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[0].delta_s, 0.5);
}

TEST(DurationHistory, TheSpreadNeverExceedsTheNominalAndUnusableSamplesAreIgnored) {
  model::ProcessModel m = TwoTasks();
  ApplyDurationHistory({{{"human", "b"}, {0.5, 10.0, 0.5, 0.5}}, {{"robot", "a"}, {0.0}}}, m);
  EXPECT_LE(m.tasks[1].durations[0].delta_s, m.tasks[1].durations[0].nominal_s);
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[0].nominal_s, 4.0);
}

}  // namespace
}  // namespace tandem::process
