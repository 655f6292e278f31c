#pragma once
// Which cubes a human's mosaic task is offered, so that the robot and a human never go for the same cube:
// the human is offered the cube nearest to their slot that the slot accepts (less those the robot's
// actions in flight take), and the robot's actions plan around every cube offered to a human task in
// flight (SceneActionPlanner). Offering one rather than all leaves the robot every other cube of a shared
// colour, so the robot waits only when the human's cube is the last one there is.

#include <set>
#include <string>
#include <vector>

#include "core/model/scene.h"

namespace tandem::execution {

// How many cubes a human task is offered: each one more is one fewer the robot may take meanwhile.
inline constexpr int kHumanObjectChoices = 1;

// The free objects `slot` accepts that are not in `taken`, nearest to the slot first (ties by id), at
// most `max`.
std::vector<std::string> OfferedObjects(const model::Scene& scene, const model::Slot& slot,
                                        const std::set<std::string>& taken, int max = kHumanObjectChoices);

}  // namespace tandem::execution
