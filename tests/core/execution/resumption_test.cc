// The model an interrupted execution resumes with: done tasks gone with what only they held, the rest as it
// was, a precedence's gap after a done task kept as a release from the resume on.

#include "core/execution/resumption.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/model/process_validation.h"

namespace tandem::execution {
namespace {

using ::testing::HasSubstr;

model::ProcessModel TwoRows() {
  model::ProcessModel m;
  m.name = "two rows";
  m.workers = {{"robot", model::WorkerKind::kRobot, {}}, {"human", model::WorkerKind::kHuman, {}}};
  m.tasks = {{"A1", {{"robot", 10, 1}}}, {"A2", {{"robot", 10, 1}, {"human", 20, 2}}}, {"B1", {{"human", 12, 2}}},
             {"B2", {{"robot", 8, 1}, {"human", 8, 2}}}};
  m.targets = {{"Row1", {"A1", "A2"}}, {"Row2", {"B1", "B2"}}};
  m.precedences = {{"Row1", "Row2", 5.0}};
  m.synergy = {{"A1", "B1", 2.0}, {"B2", "B1", 1.0}};
  return m;
}

TEST(ResumedModel, DoneTasksGoWithTheirTargetsAndSynergyAndTheirGapsBecomeReleases) {
  auto resumed = ResumedModel(TwoRows(), {{"A1", 30.0}, {"A2", 40.0}}, 42.0);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  ASSERT_EQ(resumed->tasks.size(), 2u);
  EXPECT_EQ(resumed->tasks[0].id, "B1");
  ASSERT_EQ(resumed->targets.size(), 1u);
  EXPECT_EQ(resumed->targets[0].id, "Row2");
  EXPECT_TRUE(resumed->precedences.empty()) << "Row1 is done";
  ASSERT_EQ(resumed->synergy.size(), 1u);
  EXPECT_EQ(resumed->synergy[0].robot_task_id, "B2");
  // Row1 ended at 40 s, and Row2 waits 5 s after it: 3 s after the resume at 42 s.
  ASSERT_EQ(resumed->releases.size(), 2u);
  for (const model::Release& release : resumed->releases) EXPECT_DOUBLE_EQ(release.earliest_start_s, 3.0);
  EXPECT_TRUE(model::ValidateProcessModel(*resumed).ok()) << model::ValidateProcessModel(*resumed);
}

TEST(ResumedModel, AGapAlreadyOverAndAPartlyDoneTargetKeepThePrecedenceAndNoRelease) {
  auto resumed = ResumedModel(TwoRows(), {{"A1", 10.0}}, 100.0);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->tasks.size(), 3u);
  ASSERT_EQ(resumed->precedences.size(), 1u) << "A2 still holds Row2 back";
  EXPECT_TRUE(resumed->releases.empty());
}

TEST(ResumedModel, AnUnknownDoneTaskOrNothingLeftIsRefused) {
  EXPECT_THAT(std::string(ResumedModel(TwoRows(), {{"Z9", 1.0}}, 2.0).status().message()), HasSubstr("\"Z9\""));
  const auto all = ResumedModel(TwoRows(), {{"A1", 1.0}, {"A2", 2.0}, {"B1", 3.0}, {"B2", 4.0}}, 5.0);
  EXPECT_EQ(all.status().code(), absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace tandem::execution
