#pragma once
// A port file: the port a server listens on, for whoever started it (tests, scripts) to read.

#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace tandem {

// Writes `port` to `path`, whole under another name and then renamed, so a reader never sees a partial
// number. False when it cannot be written.
inline bool WritePortFile(const std::string& path, int port) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary);
    out << port << "\n";
    if (!out) return false;
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  return !error;
}

}  // namespace tandem
