#pragma once
// The command-line names of the planners' strategies ("optimized", "multi-goal", ...), one table for every
// command and the simulated cell.

#include <map>
#include <string>

#include "tandem/v1/planner.pb.h"

namespace tandem::client {

const std::map<std::string, v1::ProcessStrategy>& ProcessStrategyNames();
const std::map<std::string, v1::ActionStrategy>& ActionStrategyNames();
// The names of a table, space separated, for a usage message.
template <typename Enum>
std::string NamesOf(const std::map<std::string, Enum>& names) {
  std::string all;
  for (const auto& [name, unused] : names) {
    if (!all.empty()) all += ' ';
    all += name;
  }
  return all;
}

}  // namespace tandem::client
