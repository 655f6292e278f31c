#include "proto/convert/json_files.h"

#include <google/protobuf/util/json_util.h>

#include <fstream>
#include <sstream>

#include "core/common/quote.h"
#include "core/common/str_cat.h"
#include "proto/convert/process_convert.h"
#include "proto/convert/scene_convert.h"

namespace tandem::convert {
namespace {

template <typename Message>
absl::StatusOr<Message> ParseJson(std::string_view json, std::string_view field) {
  Message message;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(std::string(json), &message, options);
  // The parser's message quotes the input around the error on lines of its own: kept on one line, short.
  if (!status.ok()) return absl::InvalidArgumentError(StrCat(field, ": ", Escaped(std::string(status.message()), 300, /*quotes=*/false)));
  return message;
}

}  // namespace

absl::StatusOr<model::Scene> SceneFromJson(std::string_view json, std::string_view field) {
  auto parsed = ParseJson<v1::Scene>(json, field);
  if (!parsed.ok()) return parsed.status();
  return FromProto(*parsed);
}

absl::StatusOr<model::ProcessModel> ProcessModelFromJson(std::string_view json, std::string_view field) {
  auto parsed = ParseJson<v1::ProcessModel>(json, field);
  if (!parsed.ok()) return parsed.status();
  return FromProto(*parsed);
}

absl::StatusOr<std::string> ReadTextFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(StrCat("cannot read ", path));
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

absl::StatusOr<model::Scene> ReadSceneFile(const std::string& path) {
  auto text = ReadTextFile(path);
  if (!text.ok()) return text.status();
  return SceneFromJson(*text, path);
}

absl::StatusOr<model::ProcessModel> ReadProcessModelFile(const std::string& path) {
  auto text = ReadTextFile(path);
  if (!text.ok()) return text.status();
  return ProcessModelFromJson(*text, path);
}

}  // namespace tandem::convert
