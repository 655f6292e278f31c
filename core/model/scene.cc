#include "core/model/scene.h"

#include <cmath>

#include "core/common/enum_names.h"

namespace tandem::model {

constexpr std::array<std::string_view, 2> kObjectKindNames = {"unspecified", "cube"};
constexpr std::array<std::string_view, 4> kObjectStateNames = {"unspecified", "free", "grasped", "placed"};

std::string_view ToString(ObjectKind kind) { return EnumName(kind, kObjectKindNames); }

std::string_view ToString(ObjectState state) { return EnumName(state, kObjectStateNames); }

std::optional<ObjectKind> ParseObjectKind(std::string_view name) { return EnumFromName<ObjectKind>(name, kObjectKindNames); }

std::optional<ObjectState> ParseObjectState(std::string_view name) {
  return EnumFromName<ObjectState>(name, kObjectStateNames);
}

Fixtures FixturesOf(const Scene& scene) { return {scene.robot_base, scene.obstacles}; }

double Distance(const Vector3& a, const Vector3& b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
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

const Object* FindObject(const Scene& scene, std::string_view id) {
  for (const Object& object : scene.objects) {
    if (object.id == id) return &object;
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
