#pragma once
// Names of an enum's values from one table in declaration order, both ways: what each ToString(enum) and
// Parse...(name) of core uses instead of a switch per direction. The table must list every enumerator, in
// order, for an enum whose values are 0, 1, 2, ...; its size is asserted against `kCount` where the
// caller gives it.

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace tandem {

template <typename Enum, std::size_t N>
constexpr std::string_view EnumName(Enum value, const std::array<std::string_view, N>& names) {
  const auto index = static_cast<std::size_t>(value);
  return index < N ? names[index] : std::string_view("unknown");
}

template <typename Enum, std::size_t N>
constexpr std::optional<Enum> EnumFromName(std::string_view name, const std::array<std::string_view, N>& names) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == name) return static_cast<Enum>(i);
  }
  return std::nullopt;
}

}  // namespace tandem
