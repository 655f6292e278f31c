// The action strategies as the API names them: each API value maps to the core strategy of the same name,
// and no two to one (the mapping is by name, so a value added to either enum cannot shift the others).

#include <gtest/gtest.h>

#include <cctype>
#include <set>
#include <string>

#include "server/planner_service.h"

namespace tandem::server {
namespace {

std::string CoreName(std::string_view api_name, std::string_view prefix) {
  std::string name;
  for (const char c : api_name.substr(prefix.size()))
    name += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name;
}

TEST(StrategyConvert, EveryActionStrategyMapsToTheCoreStrategyOfItsName) {
  std::set<action::ActionStrategy> seen;
  for (int value = v1::ACTION_STRATEGY_UNSPECIFIED + 1; value <= v1::ActionStrategy_MAX; ++value) {
    const auto api = static_cast<v1::ActionStrategy>(value);
    const auto core = ActionStrategyFromProto(api);
    ASSERT_TRUE(core.ok()) << v1::ActionStrategy_Name(api) << ": " << core.status();
    EXPECT_EQ(action::ToString(*core), CoreName(v1::ActionStrategy_Name(api), "ACTION_STRATEGY_"));
    EXPECT_TRUE(seen.insert(*core).second) << v1::ActionStrategy_Name(api);
  }
  // UNSPECIFIED is the paper's method; a value the API does not know is refused by its number.
  EXPECT_EQ(*ActionStrategyFromProto(v1::ACTION_STRATEGY_UNSPECIFIED), action::ActionStrategy::kMultiGoal);
  const auto unknown = ActionStrategyFromProto(static_cast<v1::ActionStrategy>(v1::ActionStrategy_MAX + 1));
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(unknown.status().message(), "strategy: unknown enum value " + std::to_string(v1::ActionStrategy_MAX + 1));
}

}  // namespace
}  // namespace tandem::server
