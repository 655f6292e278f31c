#pragma once
// Small JSON written by hand (the bridge's own bodies, not API messages: those go through protobuf's JSON
// mapping).

#include <string>
#include <string_view>

namespace tandem::web {

// `text` as a JSON string, quotes included.
std::string JsonQuoted(std::string_view text);

}  // namespace tandem::web
