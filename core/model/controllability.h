#pragma once
// Who decides when a task's token starts and ends (the paper's controllability tag): the one name of the
// idea for process models, the timeline engine and the plans it returns.

#include <string_view>

namespace tandem::model {

enum class Controllability {
  kUnspecified,            // a process model's worker without a tag: its kind decides (EffectiveControllability)
  kControllable,           // start and end decided by the planner
  kPartiallyControllable,  // start decided, end observed (a robot)
  kUncontrollable,         // start and end observed (a human)
};

std::string_view ToString(Controllability controllability);

}  // namespace tandem::model
