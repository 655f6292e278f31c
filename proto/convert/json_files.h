#pragma once
// Scenes and process models in the API's JSON mapping (the files under data/, a request's *_json field),
// read into core's types: the one reader the server, the CLI, the simulated cell, tests and benches use.
// Unknown fields are errors, so a misspelt field is named instead of silently dropped.

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/model/process_model.h"
#include "core/model/scene.h"

namespace tandem::convert {

// INVALID_ARGUMENT "<field>: <parser message>" for text that is not a tandem.v1.Scene / ProcessModel.
absl::StatusOr<model::Scene> SceneFromJson(std::string_view json, std::string_view field);
absl::StatusOr<model::ProcessModel> ProcessModelFromJson(std::string_view json, std::string_view field);

// NOT_FOUND for a file that cannot be read; otherwise as above, the field being the path.
absl::StatusOr<std::string> ReadTextFile(const std::string& path);
absl::StatusOr<model::Scene> ReadSceneFile(const std::string& path);
absl::StatusOr<model::ProcessModel> ReadProcessModelFile(const std::string& path);

}  // namespace tandem::convert
