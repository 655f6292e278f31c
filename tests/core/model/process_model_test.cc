#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/model/process_bounds.h"
#include "core/model/process_model.h"
#include "core/model/process_validation.h"

namespace tandem::model {
namespace {

using ::testing::HasSubstr;

// Two rows of two tasks: A1 robot only (10 s), A2 either (robot 10 s, human 20 s), B1 human only (12 s),
// B2 either (robot 8 s, human 8 s).
ProcessModel TwoRows() {
  ProcessModel model;
  model.name = "two-rows";
  model.workers = {{"robot", WorkerKind::kRobot, Controllability::kUnspecified},
                   {"human", WorkerKind::kHuman, Controllability::kUnspecified}};
  model.tasks = {{"A1", {{"robot", 10, 1}}},
                 {"A2", {{"robot", 10, 1}, {"human", 20, 2}}},
                 {"B1", {{"human", 12, 2}}},
                 {"B2", {{"robot", 8, 1}, {"human", 8, 2}}}};
  model.targets = {{"Row1", {"A1", "A2"}}, {"Row2", {"B1", "B2"}}};
  return model;
}

TEST(ProcessValidation, AcceptsAWellFormedModel) { EXPECT_TRUE(ValidateProcessModel(TwoRows()).ok()); }

TEST(ProcessValidation, MalformedFieldsAreNamed) {
  ProcessModel model = TwoRows();
  model.tasks[1].durations[1].worker_id = "ghost";
  auto status = ValidateProcessModel(model);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()), HasSubstr("tasks[1].durations[1].worker_id: \"ghost\" names no worker"));

  model = TwoRows();
  model.tasks[0].durations[0].delta_s = 11;
  EXPECT_THAT(std::string(ValidateProcessModel(model).message()), HasSubstr("tasks[0].durations[0].delta_s: 11"));

  model = TwoRows();
  model.targets[1].task_ids.push_back("A1");
  EXPECT_THAT(std::string(ValidateProcessModel(model).message()),
              HasSubstr("targets[1].task_ids[2]: \"A1\" already belongs to target \"Row1\""));

  model = TwoRows();
  model.precedences.push_back({"Row1", "Nope", 0});
  EXPECT_THAT(std::string(ValidateProcessModel(model).message()), HasSubstr("precedences[0].after: \"Nope\""));

  // Durations are bounded: 1e308 s once planned "OK" with an infinite makespan.
  model = TwoRows();
  model.tasks[0].durations[0].nominal_s = 1e308;
  EXPECT_THAT(std::string(ValidateProcessModel(model).message()),
              HasSubstr("tasks[0].durations[0].nominal_s: 1e+308 must be a duration > 0 and <= 86400 s"));
  model = TwoRows();
  model.max_process_time_s = 1e9;
  EXPECT_THAT(std::string(ValidateProcessModel(model).message()), HasSubstr("max_process_time_s: 1e+09"));

  model = TwoRows();
  model.releases = {{"A1", 5.0}, {"Zed", 1.0}};
  EXPECT_THAT(std::string(ValidateProcessModel(model).message()), HasSubstr("releases[1].task_id: \"Zed\" names no task"));
  model.releases = {{"A1", 5.0}, {"A1", 6.0}};
  EXPECT_THAT(std::string(ValidateProcessModel(model).message()), HasSubstr("releases[1].task_id: \"A1\" is released twice"));
  model.releases = {{"A1", -1.0}};
  EXPECT_THAT(std::string(ValidateProcessModel(model).message()), HasSubstr("releases[0].earliest_start_s: -1"));
}

TEST(ProcessValidation, AModelBeyondItsCapsIsRefusedBeforeAnyWork) {
  ProcessModel model = TwoRows();
  while (model.tasks.size() <= kMaxTasks) model.tasks.push_back(model.tasks.front());
  EXPECT_THAT(std::string(ValidateProcessModel(model).message()), HasSubstr("tasks: 1001 of them; a model holds at most 1000"));
}

TEST(ProcessValidation, TaskWithoutWorkerIsInfeasible) {
  ProcessModel model = TwoRows();
  model.tasks[2].durations.clear();
  auto status = ValidateProcessModel(model);
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(status.message()), HasSubstr("task \"B1\" has no worker"));
}

TEST(ProcessValidation, PrecedenceCycleIsNamed) {
  ProcessModel model = TwoRows();
  model.precedences = {{"Row1", "B2", 0}, {"B2", "A1", 0}};  // A1 is in Row1, which must precede B2
  auto status = ValidateProcessModel(model);
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(status.message()), HasSubstr("precedence cycle: "));
  EXPECT_THAT(std::string(status.message()), HasSubstr("B2 -> A1"));
}

TEST(ProcessValidation, HorizonBelowTheLowerBoundIsInfeasible) {
  ProcessModel model = TwoRows();
  model.max_process_time_s = 10;
  auto status = ValidateProcessModel(model);
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(status.message()), HasSubstr("max_process_time_s 10 is below the makespan lower bound"));
}

TEST(ProcessBounds, TwoWorkerLoadBoundIsTheFractionalOptimum) {
  // Robot must do A1 (10), human B1 (12). A2 is far cheaper on the robot (10 vs 20), B2 equal (8 vs 8).
  // A2 goes to the robot (ratio 1:2), then B2 fills: robot 10 + 10 + x*8, human 12 + (1-x)*8, equal at
  // x = 0: 20 s each, which here is also the integral optimum.
  const MakespanLowerBound bound = ComputeMakespanLowerBound(TwoRows());
  EXPECT_NEAR(bound.load_s, 20.0, 1e-6);
  EXPECT_NEAR(bound.critical_path_s, 12.0, 1e-9);
  EXPECT_NEAR(bound.value_s(), 20.0, 1e-6);
}

TEST(ProcessBounds, LoadBoundSplitsASharedTaskFractionally) {
  ProcessModel model = TwoRows();
  model.tasks[2].durations[0].nominal_s = 16;  // B1: human 16 -> human 16 + (1-x)*8 = robot 20 + x*8 at x = 0.25
  EXPECT_NEAR(ComputeMakespanLowerBound(model).load_s, 22.0, 1e-6);
}

TEST(ProcessBounds, CriticalPathFollowsPrecedencesThroughTargets) {
  ProcessModel model = TwoRows();
  model.precedences = {{"Row1", "Row2", 2.0}};
  // Row1 ends at max(A1 10, A2 10) = 10, Row2 tasks start at 12: B1 ends at 24.
  EXPECT_NEAR(ComputeMakespanLowerBound(model).critical_path_s, 24.0, 1e-9);
}

TEST(ReleasesAfterDoneTasks, KeepsTheLatestGapLeftFromNowForTasksStillToStart) {
  const std::vector<Precedence> precedences = {
      {"A1", "B1", 30.0}, {"A2", "B1", 5.0}, {"A1", "B2", 2.0}, {"A2", "C1", 50.0}, {"X", "B1", 99.0}};
  const std::map<std::string, double> ended_at = {{"A1", 10.0}, {"A2", 20.0}};
  const auto still_to_start = [](const std::string& task) { return task != "C1"; };
  const std::vector<Release> releases = ReleasesAfterDoneTasks(precedences, ended_at, still_to_start, 15.0);
  // B1: A1's gap ends at 40, A2's at 25 (X has not ended: no release from it): 25 s from now. B2's gap
  // (12) has passed. C1 has started.
  ASSERT_EQ(releases.size(), 1u);
  EXPECT_EQ(releases[0].task_id, "B1");
  EXPECT_NEAR(releases[0].earliest_start_s, 25.0, 1e-12);
}

}  // namespace
}  // namespace tandem::model
