#include "core/model/scene_validation.h"

#include <cctype>
#include <cmath>
#include <set>
#include <string>
#include <tuple>
#include <unordered_map>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::model {
namespace {

absl::Status Invalid(std::string_view field, std::string_view what) {
  return absl::InvalidArgumentError(StrCat(field, ": ", what));
}

bool IsIdCharacter(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
}

absl::Status ValidateFinite(double value, std::string_view field) {
  if (std::isfinite(value)) return absl::OkStatus();
  return Invalid(field, StrCat(value, " is not a finite number"));
}

absl::Status ValidateCoordinate(double value, std::string_view field) {
  if (std::isfinite(value) && std::abs(value) <= kMaxCoordinate_m) return absl::OkStatus();
  return Invalid(field, StrCat(value, " m is not a coordinate within ", kMaxCoordinate_m, " m of the cell's origin"));
}

// A size, radius or length: positive and at most kMaxSize_m.
absl::Status ValidatePositive(double value, std::string_view field) {
  if (std::isfinite(value) && value > 0.0 && value <= kMaxSize_m) return absl::OkStatus();
  return Invalid(field, StrCat(value, " must be a length > 0 and <= ", kMaxSize_m, " m"));
}

absl::Status ValidateVector(const Vector3& v, std::string_view field,
                            absl::Status (*check)(double, std::string_view)) {
  if (auto s = check(v.x, StrCat(field, ".x")); !s.ok()) return s;
  if (auto s = check(v.y, StrCat(field, ".y")); !s.ok()) return s;
  return check(v.z, StrCat(field, ".z"));
}

absl::Status ValidateShape(const Shape& shape, std::string_view field) {
  if (std::holds_alternative<std::monostate>(shape)) {
    return Invalid(field, "no geometry given (set box, cylinder or sphere)");
  }
  if (const auto* box = std::get_if<Box>(&shape)) {
    return ValidateVector(box->size, StrCat(field, ".box.size"), ValidatePositive);
  }
  if (const auto* cylinder = std::get_if<Cylinder>(&shape)) {
    if (auto s = ValidatePositive(cylinder->radius, StrCat(field, ".cylinder.radius")); !s.ok()) {
      return s;
    }
    return ValidatePositive(cylinder->length, StrCat(field, ".cylinder.length"));
  }
  return ValidatePositive(std::get<Sphere>(shape).radius, StrCat(field, ".sphere.radius"));
}

}  // namespace

absl::Status ValidateId(std::string_view id, std::string_view field) {
  bool well_formed = !id.empty() && id.size() <= 64;
  for (char c : id) well_formed = well_formed && IsIdCharacter(c);
  if (well_formed) return absl::OkStatus();
  return Invalid(field, StrCat(Quoted(id), " is not a valid id (1 to 64 characters of A-Z a-z 0-9 _ . -)"));
}

absl::Status ValidateSlotLabel(std::string_view label, std::string_view field) {
  size_t letters = 0;
  while (letters < label.size() && std::isupper(static_cast<unsigned char>(label[letters]))) ++letters;
  const std::string_view digits = label.substr(letters);
  bool well_formed = letters >= 1 && letters <= 2 && !digits.empty() && digits.size() <= 3 && digits[0] != '0';
  for (char c : digits) well_formed = well_formed && std::isdigit(static_cast<unsigned char>(c));
  if (well_formed) return absl::OkStatus();
  return Invalid(field, StrCat(Quoted(label),
                                     " is not a valid slot label (column letters then row number, e.g. \"A1\")"));
}

absl::Status ValidateTags(const Tags& tags, std::string_view field) {
  if (tags.size() > kMaxTagsPerItem) {
    return Invalid(field, StrCat(tags.size(), " tags; an object or slot carries at most ", kMaxTagsPerItem));
  }
  for (const auto& [key, value] : tags) {
    bool key_ok = !key.empty() && key.size() <= 32 && std::islower(static_cast<unsigned char>(key[0]));
    for (char c : key) {
      key_ok = key_ok && (std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) ||
                          c == '_');
    }
    if (!key_ok) {
      return Invalid(field, StrCat("key ", Quoted(key), " is not a valid tag key ([a-z][a-z0-9_]{0,31})"));
    }
    bool value_ok = !value.empty() && value.size() <= 64;
    for (char c : value) value_ok = value_ok && c > ' ' && c <= '~';
    if (!value_ok) {
      return Invalid(StrCat(field, "[", key, "]"),
                     StrCat(Quoted(value), " is not a valid tag value (1 to 64 printable characters, no spaces)"));
    }
  }
  return absl::OkStatus();
}

absl::Status ValidateTagFilter(const Tags& tags, std::string_view field) {
  if (tags.size() > kMaxTagFilters) {
    return Invalid(field, StrCat(tags.size(), " tags; a filter takes at most ", kMaxTagFilters));
  }
  return ValidateTags(tags, field);
}

absl::Status ValidatePose(const Pose& pose, std::string_view field) {
  if (auto s = ValidateVector(pose.position, StrCat(field, ".position"), ValidateCoordinate); !s.ok()) return s;
  const Quaternion& q = pose.orientation;
  const std::string orientation = StrCat(field, ".orientation");
  for (auto [value, name] : {std::pair{q.x, "x"}, {q.y, "y"}, {q.z, "z"}, {q.w, "w"}}) {
    if (auto s = ValidateFinite(value, StrCat(orientation, ".", name)); !s.ok()) return s;
  }
  const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (std::abs(norm - 1.0) <= kUnitQuaternionTolerance) return absl::OkStatus();
  return Invalid(orientation, StrCat("quaternion (x=", q.x, ", y=", q.y, ", z=", q.z, ", w=", q.w, ") has norm ",
                                     norm, ", not 1 (tolerance ", kUnitQuaternionTolerance, ")"));
}

absl::Status ValidateObject(const Object& object, std::string_view field) {
  if (auto s = ValidateId(object.id, StrCat(field, ".id")); !s.ok()) return s;
  if (object.kind == ObjectKind::kUnspecified) {
    return Invalid(StrCat(field, ".kind"), "must be set (e.g. OBJECT_KIND_CUBE)");
  }
  if (auto s = ValidateTags(object.tags, StrCat(field, ".tags")); !s.ok()) return s;
  if (auto s = ValidatePose(object.pose, StrCat(field, ".pose")); !s.ok()) return s;
  if (auto s = ValidateVector(object.size, StrCat(field, ".size"), ValidatePositive); !s.ok()) return s;
  const std::string slot_field = StrCat(field, ".slot_label");
  if (object.state == ObjectState::kPlaced) {
    if (object.slot_label.empty()) return Invalid(slot_field, "must name the slot of a PLACED object");
    return ValidateSlotLabel(object.slot_label, slot_field);
  }
  if (!object.slot_label.empty()) {
    return Invalid(slot_field, StrCat(Quoted(object.slot_label), " given but state is ",
                                            ToString(object.state), "; only a PLACED object occupies a slot"));
  }
  return absl::OkStatus();
}

absl::Status ValidateSlot(const Slot& slot, std::string_view field) {
  if (auto s = ValidateSlotLabel(slot.label, StrCat(field, ".label")); !s.ok()) return s;
  if (auto s = ValidatePose(slot.pose, StrCat(field, ".pose")); !s.ok()) return s;
  if (auto s = ValidateTags(slot.required_tags, StrCat(field, ".required_tags")); !s.ok()) return s;
  if (slot.filled_by.empty()) return absl::OkStatus();
  return ValidateId(slot.filled_by, StrCat(field, ".filled_by"));
}

absl::Status ValidateObstacle(const Obstacle& obstacle, std::string_view field) {
  if (auto s = ValidateId(obstacle.id, StrCat(field, ".id")); !s.ok()) return s;
  if (auto s = ValidateShape(obstacle.shape, StrCat(field, ".shape")); !s.ok()) return s;
  return ValidatePose(obstacle.pose, StrCat(field, ".pose"));
}

absl::Status ValidateRobotConfiguration(const RobotConfiguration& robot, std::string_view field) {
  if (robot.joint_names.size() != robot.positions.size()) {
    return Invalid(field, StrCat(robot.joint_names.size(), " joint_names but ", robot.positions.size(),
                                 " positions; give one position per joint"));
  }
  std::set<std::string_view> seen;
  for (size_t i = 0; i < robot.joint_names.size(); ++i) {
    const std::string name_field = StrCat(field, ".joint_names[", i, "]");
    if (robot.joint_names[i].empty()) return Invalid(name_field, "is empty");
    if (!seen.insert(robot.joint_names[i]).second) {
      return Invalid(name_field, StrCat(Quoted(robot.joint_names[i]), " appears twice"));
    }
    if (auto s = ValidateFinite(robot.positions[i], StrCat(field, ".positions[", i, "]")); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status ValidateHumanState(const HumanState& human, std::string_view field) {
  return ValidatePose(human.pose, StrCat(field, ".pose"));
}

absl::Status ValidateSeparationMonitoring(const SeparationMonitoring& m, std::string_view field) {
  const std::string protective = StrCat(field, ".protective_distance_m");
  const std::string slowdown = StrCat(field, ".slowdown_distance_m");
  if (auto s = ValidateFinite(m.protective_distance_m, protective); !s.ok()) return s;
  if (auto s = ValidateFinite(m.slowdown_distance_m, slowdown); !s.ok()) return s;
  if (m.protective_distance_m < 0.0) return Invalid(protective, StrCat(m.protective_distance_m, " m must be >= 0"));
  if (m.slowdown_distance_m <= m.protective_distance_m) {
    return Invalid(slowdown, StrCat(m.slowdown_distance_m, " m must exceed protective_distance_m ",
                                    m.protective_distance_m, " m"));
  }
  if (m.slowdown_distance_m > kMaxSlowdownDistance_m) {
    return Invalid(slowdown, StrCat(m.slowdown_distance_m, " m must be <= ", kMaxSlowdownDistance_m, " m"));
  }
  if (m.reduced_speed_fraction > 0.0 && m.reduced_speed_fraction <= 1.0) return absl::OkStatus();
  return Invalid(StrCat(field, ".reduced_speed_fraction"),
                 StrCat(m.reduced_speed_fraction, " must be a fraction of full speed in (0, 1]"));
}

absl::Status ValidateScene(const Scene& scene) {
  if (scene.name.size() > 128) return Invalid("name", StrCat(scene.name.size(), " characters; at most 128"));
  for (auto [count, cap, field] : {std::tuple{scene.obstacles.size(), kMaxObstacles, "obstacles"},
                                   std::tuple{scene.objects.size(), kMaxObjects, "objects"},
                                   std::tuple{scene.slots.size(), kMaxSlots, "slots"}}) {
    if (count > cap) return Invalid(field, StrCat(count, " of them; a scene holds at most ", cap));
  }
  if (auto s = ValidatePose(scene.robot_base, "robot_base"); !s.ok()) return s;
  if (auto s = ValidateRobotConfiguration(scene.robot, "robot"); !s.ok()) return s;
  if (auto s = ValidateHumanState(scene.human, "human"); !s.ok()) return s;
  if (auto s = ValidateSeparationMonitoring(scene.separation_monitoring, "separation_monitoring"); !s.ok()) {
    return s;
  }

  std::unordered_map<std::string_view, size_t> obstacle_index;
  for (size_t i = 0; i < scene.obstacles.size(); ++i) {
    const std::string field = StrCat("obstacles[", i, "]");
    if (auto s = ValidateObstacle(scene.obstacles[i], field); !s.ok()) return s;
    auto [it, inserted] = obstacle_index.emplace(scene.obstacles[i].id, i);
    if (!inserted) {
      return Invalid(StrCat(field, ".id"),
                     StrCat(Quoted(scene.obstacles[i].id), " duplicates obstacles[", it->second, "]"));
    }
  }
  std::unordered_map<std::string_view, size_t> slot_index;
  for (size_t i = 0; i < scene.slots.size(); ++i) {
    const std::string field = StrCat("slots[", i, "]");
    if (auto s = ValidateSlot(scene.slots[i], field); !s.ok()) return s;
    auto [it, inserted] = slot_index.emplace(scene.slots[i].label, i);
    if (!inserted) {
      return Invalid(StrCat(field, ".label"),
                     StrCat(Quoted(scene.slots[i].label), " duplicates slots[", it->second, "]"));
    }
  }
  std::unordered_map<std::string_view, size_t> object_index;
  std::unordered_map<std::string_view, size_t> occupant_of_slot;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& object = scene.objects[i];
    const std::string field = StrCat("objects[", i, "]");
    if (auto s = ValidateObject(object, field); !s.ok()) return s;
    auto [it, inserted] = object_index.emplace(object.id, i);
    if (!inserted) {
      return Invalid(StrCat(field, ".id"), StrCat(Quoted(object.id), " duplicates objects[", it->second, "]"));
    }
    if (object.slot_label.empty()) continue;
    if (!slot_index.count(object.slot_label)) {
      return Invalid(StrCat(field, ".slot_label"),
                     StrCat(Quoted(object.slot_label), " names no slot of the scene"));
    }
    auto [occupant, free] = occupant_of_slot.emplace(object.slot_label, i);
    if (!free) {
      return Invalid(StrCat(field, ".slot_label"),
                     StrCat(Quoted(object.slot_label), " is already filled by objects[", occupant->second, "] (",
                                  Quoted(scene.objects[occupant->second].id), ")"));
    }
  }
  for (size_t i = 0; i < scene.slots.size(); ++i) {
    const Slot& slot = scene.slots[i];
    if (slot.filled_by.empty()) continue;
    const std::string field = StrCat("slots[", i, "].filled_by");
    auto object = object_index.find(slot.filled_by);
    if (object == object_index.end()) {
      return Invalid(field, StrCat(Quoted(slot.filled_by), " names no object of the scene"));
    }
    const Object& occupant = scene.objects[object->second];
    if (occupant.slot_label != slot.label) {
      return Invalid(field, StrCat(Quoted(slot.filled_by), " but that object (objects[", object->second,
                                         "]) has slot_label ", Quoted(occupant.slot_label)));
    }
  }
  return absl::OkStatus();
}

}  // namespace tandem::model
