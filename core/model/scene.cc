#include "core/model/scene.h"

namespace tandem::model {

std::string_view ToString(ObjectKind kind) {
  switch (kind) {
    case ObjectKind::kCube:
      return "cube";
    case ObjectKind::kUnspecified:
      break;
  }
  return "unspecified";
}

std::string_view ToString(ObjectState state) {
  switch (state) {
    case ObjectState::kFree:
      return "free";
    case ObjectState::kGrasped:
      return "grasped";
    case ObjectState::kPlaced:
      return "placed";
    case ObjectState::kUnspecified:
      break;
  }
  return "unspecified";
}

std::optional<ObjectKind> ParseObjectKind(std::string_view name) {
  for (ObjectKind kind : {ObjectKind::kUnspecified, ObjectKind::kCube}) {
    if (ToString(kind) == name) return kind;
  }
  return std::nullopt;
}

std::optional<ObjectState> ParseObjectState(std::string_view name) {
  for (ObjectState state : {ObjectState::kUnspecified, ObjectState::kFree, ObjectState::kGrasped,
                            ObjectState::kPlaced}) {
    if (ToString(state) == name) return state;
  }
  return std::nullopt;
}

bool HasAllTags(const Tags& tags, const Tags& required) {
  for (const auto& [key, value] : required) {
    auto it = tags.find(key);
    if (it == tags.end() || it->second != value) return false;
  }
  return true;
}

const Slot* FindSlot(const Scene& scene, std::string_view label) {
  for (const Slot& slot : scene.slots) {
    if (slot.label == label) return &slot;
  }
  return nullptr;
}

bool PlaceObjectInSlot(Scene& scene, std::string_view object_id, std::string_view slot_label) {
  const Slot* slot = FindSlot(scene, slot_label);
  if (slot == nullptr) return false;
  for (Object& object : scene.objects) {
    if (object.id != object_id) continue;
    object.pose = slot->pose;
    object.state = ObjectState::kPlaced;
    object.slot_label = slot->label;
    return true;
  }
  return false;
}

}  // namespace tandem::model
