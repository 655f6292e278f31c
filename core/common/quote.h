#pragma once
// Caller-supplied text inside a message or a log line: control characters escaped (the text stays on one
// line and cannot forge another), quotes and backslashes escaped, and only a short prefix kept (a 10 KB
// value once made its own error message too large to send).

#include <cstddef>
#include <string>
#include <string_view>

#include "core/common/str_cat.h"

namespace tandem {

// `text` escaped (quotes too, unless `quotes` is false), at most `max_chars` of it, then "...(N bytes)"
// when it was longer.
inline std::string Escaped(std::string_view text, std::size_t max_chars, bool quotes = true) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string escaped;
  for (std::size_t i = 0; i < text.size() && i < max_chars; ++i) {
    const char c = text[i];
    if (quotes && (c == '"' || c == '\\')) {
      escaped += '\\';
      escaped += c;
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      escaped += "\\x";
      escaped += kHex[(c >> 4) & 0xf];
      escaped += kHex[c & 0xf];
    } else {
      escaped += c;
    }
  }
  if (text.size() > max_chars) escaped += StrCat("...(", text.size(), " bytes)");
  return escaped;
}

// `text` in double quotes for a message: Escaped, at most 64 characters.
inline std::string Quoted(std::string_view text) {
  // Appended, not a "\"" + ... chain: GCC 12 at -O3 sees a false -Wrestrict overlap in that.
  std::string quoted = "\"";
  quoted += Escaped(text, 64);
  quoted += '"';
  return quoted;
}

}  // namespace tandem
