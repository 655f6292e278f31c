// The executive's enums as the API names them: each core value maps to the API value of the same name,
// and no two to one (the mapping is by name, so a value added to either enum cannot shift the others).

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <set>
#include <string>

#include "proto/convert/execution/execution_convert.h"

namespace tandem::convert {
namespace {

std::string ApiName(std::string_view prefix, std::string_view core_name) {
  std::string name(prefix);
  for (const char c : core_name) name += c == ' ' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return name;
}

TEST(ExecutionConvert, EveryEventKindMapsToTheApiKindOfItsName) {
  std::set<int> seen;
  for (int k = 0; k <= static_cast<int>(execution::ExecutionEventKind::kResumed); ++k) {
    const auto kind = static_cast<execution::ExecutionEventKind>(k);
    const v1::ExecutionEventKind api = ToProto(kind);
    EXPECT_EQ(v1::ExecutionEventKind_Name(api), ApiName("EXECUTION_EVENT_KIND_", execution::ToString(kind)));
    EXPECT_TRUE(seen.insert(api).second) << v1::ExecutionEventKind_Name(api);
  }
  // Every API kind but UNSPECIFIED has its core kind.
  EXPECT_EQ(seen.size(), static_cast<size_t>(v1::ExecutionEventKind_MAX));
}

TEST(ExecutionConvert, EveryTaskStatusMapsToTheApiStatusOfItsName) {
  std::set<int> seen;
  for (int s = 0; s <= static_cast<int>(execution::TaskStatus::kDone); ++s) {
    const auto status = static_cast<execution::TaskStatus>(s);
    const v1::TaskStatus api = ToProto(status);
    EXPECT_EQ(v1::TaskStatus_Name(api), ApiName("TASK_STATUS_", execution::ToString(status)));
    EXPECT_TRUE(seen.insert(api).second);
  }
  EXPECT_EQ(seen.size(), static_cast<size_t>(v1::TaskStatus_MAX));
}

}  // namespace
}  // namespace tandem::convert
