#pragma once
// Where the data shipped with an executable (robot URDF, scenes) lies: relative to the running executable
// (installed: PREFIX/bin -> PREFIX/share/tandem; in the build tree, build/share/tandem links to the source's
// data/), so an installed tree works wherever it is put and never reads the tree it was built from.

#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

namespace tandem {

// `relative` (e.g. "robot/ur5_track.urdf") under the data directory found at `data_dir_from_binary` from
// the executable's directory (each executable's build defines it).
inline std::string ShippedDataFile(std::string_view data_dir_from_binary, std::string_view relative) {
  std::error_code error;
  const std::filesystem::path executable = std::filesystem::read_symlink("/proc/self/exe", error);
  return (executable.parent_path() / data_dir_from_binary / relative).lexically_normal().string();
}

}  // namespace tandem
