#pragma once
// The repository's files for tests: paths under $TANDEM_SOURCE_DIR (the test registration sets it to the
// repository root) and its scenes read through the one JSON reader (proto/convert/json_files.h).

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "core/model/scene.h"
#include "proto/convert/json_files.h"

namespace tandem::testing {

// The path of a file of the repository, e.g. "data/robot/ur5_track.urdf".
inline std::string SourcePath(const std::string& relative) {
  const char* root = std::getenv("TANDEM_SOURCE_DIR");
  if (root == nullptr) throw std::runtime_error("TANDEM_SOURCE_DIR is not set (run the test through ctest)");
  return std::string(root) + "/" + relative;
}

// data/scenes/<name>.json; throws when it cannot be read, so no test runs on a partial scene.
inline model::Scene ShippedScene(const std::string& name) {
  auto scene = convert::ReadSceneFile(SourcePath("data/scenes/" + name + ".json"));
  if (!scene.ok()) throw std::runtime_error(std::string(scene.status().message()));
  return *std::move(scene);
}

}  // namespace tandem::testing
