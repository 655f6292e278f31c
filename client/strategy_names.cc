#include "client/strategy_names.h"

namespace tandem::client {

const std::map<std::string, v1::ProcessStrategy>& ProcessStrategyNames() {
  static const std::map<std::string, v1::ProcessStrategy> names = {
      {"optimized", v1::PROCESS_STRATEGY_OPTIMIZED},       {"depth-first", v1::PROCESS_STRATEGY_DEPTH_FIRST},
      {"hr-balancing", v1::PROCESS_STRATEGY_HR_BALANCING}, {"weighted-a-star", v1::PROCESS_STRATEGY_WEIGHTED_A_STAR},
      {"feasible", v1::PROCESS_STRATEGY_FEASIBLE},         {"fixed-duration", v1::PROCESS_STRATEGY_FIXED_DURATION}};
  return names;
}

const std::map<std::string, v1::ActionStrategy>& ActionStrategyNames() {
  static const std::map<std::string, v1::ActionStrategy> names = {
      {"multi-goal", v1::ACTION_STRATEGY_MULTI_GOAL},
      {"single-goal", v1::ACTION_STRATEGY_SINGLE_GOAL},
      {"precomputed", v1::ACTION_STRATEGY_PRECOMPUTED},
      {"lookahead", v1::ACTION_STRATEGY_LOOKAHEAD},
      {"joint-nearest-goal", v1::ACTION_STRATEGY_JOINT_NEAREST_GOAL}};
  return names;
}

}  // namespace tandem::client
