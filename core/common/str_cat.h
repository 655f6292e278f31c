#pragma once
// StrCat: concatenates strings, string views and numbers into one string, for status messages.
// Ours rather than absl::StrCat because Debian's Abseil keeps its own string_view type, which does not
// accept std::string_view. Floating-point numbers print in their shortest form that reads back as the
// same value, so that a message never shows a bad value rounded onto the limit it broke.

#include <charconv>
#include <sstream>
#include <string>
#include <type_traits>

namespace tandem {
namespace str_cat_internal {

template <typename Part>
void Append(std::ostringstream& out, const Part& part) {
  if constexpr (std::is_floating_point_v<Part>) {
    char digits[64];
    const std::to_chars_result written = std::to_chars(digits, digits + sizeof digits, part);
    out.write(digits, written.ptr - digits);
  } else {
    out << part;
  }
}

}  // namespace str_cat_internal

template <typename... Parts>
std::string StrCat(const Parts&... parts) {
  std::ostringstream out;
  (str_cat_internal::Append(out, parts), ...);
  return out.str();
}

}  // namespace tandem
