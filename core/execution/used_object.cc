#include "core/execution/used_object.h"

#include <algorithm>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::execution {
namespace {

std::string TagsText(const model::Tags& tags) {
  std::string text;
  for (const auto& [key, value] : tags) text += StrCat(text.empty() ? "" : ", ", Escaped(key, 32), "=", Escaped(value, 32));
  return StrCat("{", text, "}");
}

}  // namespace

absl::Status CheckUsedObject(const model::Scene& scene, const model::Slot& slot, const std::string& task_id,
                             const std::string& object_id, const std::map<std::string, std::string>& held) {
  const auto object = std::find_if(scene.objects.begin(), scene.objects.end(),
                                   [&](const model::Object& o) { return o.id == object_id; });
  const std::string named = StrCat("object_id: ", Quoted(object_id));
  if (object == scene.objects.end()) return absl::InvalidArgumentError(StrCat(named, " is no object of the scene"));
  if (!model::HasAllTags(object->tags, slot.required_tags)) {
    return absl::InvalidArgumentError(StrCat(named, " has tags ", TagsText(object->tags), "; slot ", slot.label,
                                             " requires ", TagsText(slot.required_tags)));
  }
  if (object->state == model::ObjectState::kPlaced && object->slot_label != slot.label) {
    return absl::FailedPreconditionError(StrCat(named, " is placed in slot ", object->slot_label, ", not free for slot ",
                                                slot.label));
  }
  if (!slot.filled_by.empty() && slot.filled_by != object_id) {
    return absl::FailedPreconditionError(StrCat(named, ": slot ", slot.label, " already holds ", Quoted(slot.filled_by)));
  }
  if (const auto holder = held.find(object_id); holder != held.end() && holder->second != task_id) {
    return absl::FailedPreconditionError(StrCat(named, " is taken by task ", holder->second, ", which is under way"));
  }
  return absl::OkStatus();
}

}  // namespace tandem::execution
