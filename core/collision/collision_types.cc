#include "core/collision/collision_types.h"

#include "core/common/enum_names.h"

namespace tandem::collision {

constexpr std::array<std::string_view, 5> kEntityKindNames = {"robot_link", "attached_object", "obstacle", "object", "human"};

std::string_view ToString(EntityKind kind) { return EnumName(kind, kEntityKindNames); }

}  // namespace tandem::collision
