#include "core/collision/collision_types.h"

#include <cmath>

#include "core/common/enum_names.h"
#include "core/common/str_cat.h"

namespace tandem::collision {

constexpr std::array<std::string_view, 5> kEntityKindNames = {"robot_link", "attached_object", "obstacle", "object", "human"};

std::string_view ToString(EntityKind kind) { return EnumName(kind, kEntityKindNames); }

absl::Status ValidateSafetyMargin(const SafetyMargin& margin) {
  const auto check = [](const char* field, double value) {
    if (std::isfinite(value) && value >= 0.0 && value <= kMaxSafetyMargin) return absl::OkStatus();
    return absl::InvalidArgumentError(StrCat(field, ": ", value, " m must be within [0, ", kMaxSafetyMargin, "] m"));
  };
  if (absl::Status s = check("safety margin", margin.margin_m); !s.ok()) return s;
  return check("sweep allowance", margin.sweep_allowance_m);
}

}  // namespace tandem::collision
