#include "proto/convert/process_convert.h"

#include <gtest/gtest.h>

namespace tandem::convert {
namespace {

model::ProcessModel TwoWorkerModel() {
  model::ProcessModel m;
  m.name = "pair";
  m.workers = {{"robot", model::WorkerKind::kRobot, {}}, {"human", model::WorkerKind::kHuman, {}}};
  m.tasks = {{"A", {{"robot", 6.0, 0.5}, {"human", 5.0, 2.0}}}, {"B", {{"robot", 7.0, 0.5}, {"human", 4.0, 1.0}}}};
  m.targets = {{"T", {"A", "B"}}};
  m.synergy = {{"A", "B", 1.25, /*blocking=*/false}, {"B", "A", 4.0, /*blocking=*/true}};
  return m;
}

// A synergy entry keeps what it says through the API: its cost, and whether the pair may overlap at all.
TEST(ProcessConvert, SynergyEntriesRoundTripWithTheirBlockingFlag) {
  const model::ProcessModel m = TwoWorkerModel();
  const v1::ProcessModel out = ToProto(m);
  ASSERT_EQ(out.synergy_size(), 2);
  EXPECT_FALSE(out.synergy(0).blocking());
  EXPECT_TRUE(out.synergy(1).blocking());
  const auto back = FromProto(out);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->synergy.size(), m.synergy.size());
  for (size_t e = 0; e < m.synergy.size(); ++e) {
    EXPECT_EQ(back->synergy[e].robot_task_id, m.synergy[e].robot_task_id);
    EXPECT_EQ(back->synergy[e].human_task_id, m.synergy[e].human_task_id);
    EXPECT_EQ(back->synergy[e].extra_s, m.synergy[e].extra_s);
    EXPECT_EQ(back->synergy[e].blocking, m.synergy[e].blocking);
  }
}

}  // namespace
}  // namespace tandem::convert
