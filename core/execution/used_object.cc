#include "core/execution/used_object.h"

#include <algorithm>

#include "core/common/quote.h"
#include "core/common/str_cat.h"
#include "core/process/mosaic_model.h"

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
  const model::Object* object = model::FindObject(scene, object_id);
  const std::string named = StrCat("object_id: ", Quoted(object_id));
  if (object == nullptr) return absl::InvalidArgumentError(StrCat(named, " is no object of the scene"));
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

std::string CubeThatFilled(const model::Scene& scene, const model::Slot& slot, const std::vector<std::string>& offered) {
  for (const std::string& id : offered) {
    const model::Object* cube = model::FindObject(scene, id);
    if (cube != nullptr && cube->state == model::ObjectState::kFree) return id;
  }
  const model::Object* first = nullptr;
  for (const model::Object& cube : scene.objects) {
    if (cube.state != model::ObjectState::kFree || !model::HasAllTags(cube.tags, slot.required_tags)) continue;
    if (first == nullptr || cube.id < first->id) first = &cube;
  }
  return first != nullptr ? first->id : std::string();
}

std::vector<std::string> TasksWhoseSlotEmptied(const std::vector<TaskProgress>& tasks, const model::Scene& scene,
                                               const std::set<std::string>& recording) {
  std::vector<std::string> emptied;
  for (const TaskProgress& task : tasks) {
    if (task.status != TaskStatus::kDone) continue;
    const std::optional<std::string> label = process::SlotOfMosaicTask(task.task_id);
    if (!label || recording.count(*label)) continue;
    const model::Slot* slot = model::FindSlot(scene, *label);
    if (slot != nullptr && slot->filled_by.empty()) emptied.push_back(task.task_id);
  }
  return emptied;
}

}  // namespace tandem::execution
