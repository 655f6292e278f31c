#include "core/execution/planned_pick.h"

#include <algorithm>
#include <cmath>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::execution {

std::optional<std::string> WhyPickNoLongerHolds(const model::Scene& scene, const PlannedPick& pick,
                                                bool grasped_by_it) {
  const model::Object* object = model::FindObject(scene, pick.object_id);
  if (object == nullptr) return StrCat("cube ", Quoted(pick.object_id), " is gone from the scene");
  const model::ObjectState holds = grasped_by_it ? model::ObjectState::kGrasped : model::ObjectState::kFree;
  if (object->state != holds) {
    return StrCat("cube ", Quoted(pick.object_id), " is ", model::ToString(object->state),
                  object->slot_label.empty() ? "" : StrCat(" in slot ", object->slot_label));
  }
  const double moved = model::Distance(object->pose.position, pick.position);
  if (moved > kGraspTolerance_m) {
    return StrCat("cube ", Quoted(pick.object_id), " moved ", std::lround(moved * 1000.0),
                  " mm from where its grasp was planned");
  }
  return std::nullopt;
}

}  // namespace tandem::execution
