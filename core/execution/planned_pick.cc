#include "core/execution/planned_pick.h"

#include <algorithm>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::execution {

std::optional<std::string> WhyPickNoLongerHolds(const model::Scene& scene, const PlannedPick& pick) {
  const auto object = std::find_if(scene.objects.begin(), scene.objects.end(),
                                   [&](const model::Object& o) { return o.id == pick.object_id; });
  if (object == scene.objects.end()) return StrCat("cube ", Quoted(pick.object_id), " is gone from the scene");
  if (object->state != model::ObjectState::kFree) {
    return StrCat("cube ", Quoted(pick.object_id), " is ", model::ToString(object->state),
                  object->slot_label.empty() ? "" : StrCat(" in slot ", object->slot_label));
  }
  const double moved = model::Distance(object->pose.position, pick.position);
  if (moved > kGraspTolerance_m) {
    return StrCat("cube ", Quoted(pick.object_id), " moved ", static_cast<int>(moved * 1000.0 + 0.5),
                  " mm from where its grasp was planned");
  }
  return std::nullopt;
}

}  // namespace tandem::execution
