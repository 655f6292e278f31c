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
  // Not observed: as estimated.
  EXPECT_DOUBLE_EQ(m.tasks[0].durations[0].nominal_s, 4.0);
  EXPECT_DOUBLE_EQ(m.tasks[1].durations[0].nominal_s, 5.0);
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
