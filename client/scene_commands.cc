#include "client/scene_commands.h"

#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "client/table.h"
#include "tandem/v1/scene.grpc.pb.h"

namespace tandem::client {
namespace {

std::string JoinTags(const google::protobuf::Map<std::string, std::string>& tags) {
  std::map<std::string, std::string> sorted(tags.begin(), tags.end());
  std::string joined;
  for (const auto& [key, value] : sorted) {
    if (!joined.empty()) joined += ',';
    joined.append(key).append("=").append(value);
  }
  return joined;
}

std::string StateName(v1::ObjectState state) {
  switch (state) {
    case v1::OBJECT_STATE_FREE:
      return "free";
    case v1::OBJECT_STATE_GRASPED:
      return "grasped";
    case v1::OBJECT_STATE_PLACED:
      return "placed";
    default:
      return "-";
  }
}

// Parses "key=value" options into a tag map; false (with a message) on a malformed one.
bool ParseTagOptions(const std::vector<std::string>& options, google::protobuf::Map<std::string, std::string>* tags) {
  for (const auto& option : options) {
    const auto equals = option.find('=');
    if (equals == std::string::npos || equals == 0) {
      std::cerr << "tandem: --tag \"" << option << "\" is not KEY=VALUE (e.g. --tag color=blue)\n";
      return false;
    }
    (*tags)[option.substr(0, equals)] = option.substr(equals + 1);
  }
  return true;
}

int Import(const GlobalOptions& options, const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::cerr << "tandem: cannot read scene file \"" << file << "\"\n";
    return kExitInputError;
  }
  std::stringstream content;
  content << in.rdbuf();
  v1::ImportSceneRequest request;
  request.set_scene_json(content.str());  // the server parses it, so every caller gets the same checks
  v1::ImportSceneResponse response;
  auto stub = v1::SceneService::NewStub(Channel(options));
  const grpc::Status status = stub->ImportScene(CallContext(options).get(), request, &response);
  if (!status.ok()) return ReportFailure("scene import of \"" + file + "\"", status, options);
  if (options.json) {
    PrintJson(response);
  } else {
    std::cout << "imported " << file << ": " << response.object_count() << " objects, " << response.slot_count()
              << " slots, " << response.obstacle_count() << " obstacles (scene version " << response.version()
              << ")\n";
  }
  return kExitOk;
}

int ListObjects(const GlobalOptions& options, const std::vector<std::string>& tag_options) {
  v1::ListObjectsRequest request;
  if (!ParseTagOptions(tag_options, request.mutable_tags())) return kExitUsage;
  request.set_page_size(1000);
  auto stub = v1::SceneService::NewStub(Channel(options));
  v1::ListObjectsResponse all;
  do {  // follow the pages so the user sees everything
    v1::ListObjectsResponse page;
    const grpc::Status status = stub->ListObjects(CallContext(options).get(), request, &page);
    if (!status.ok()) return ReportFailure("scene list", status, options);
    for (auto& object : *page.mutable_objects()) *all.add_objects() = std::move(object);
    request.set_page_token(page.next_page_token());
  } while (!request.page_token().empty());

  if (options.json) {
    PrintJson(all);
    return kExitOk;
  }
  Table table({"ID", "TAGS", "STATE", "SLOT", "X", "Y", "Z"});
  for (const auto& object : all.objects()) {
    const auto& p = object.pose().position();
    table.AddRow({object.id(), JoinTags(object.tags()), StateName(object.state()),
                  object.slot_label().empty() ? "-" : object.slot_label(), FormatNumber(p.x()), FormatNumber(p.y()),
                  FormatNumber(p.z())});
  }
  table.Print(std::cout);
  std::cout << all.objects_size() << " objects\n";
  return kExitOk;
}

int ListSlots(const GlobalOptions& options, const std::vector<std::string>& tag_options) {
  v1::ListSlotsRequest request;
  if (!ParseTagOptions(tag_options, request.mutable_required_tags())) return kExitUsage;
  request.set_page_size(1000);
  auto stub = v1::SceneService::NewStub(Channel(options));
  v1::ListSlotsResponse all;
  do {
    v1::ListSlotsResponse page;
    const grpc::Status status = stub->ListSlots(CallContext(options).get(), request, &page);
    if (!status.ok()) return ReportFailure("scene slots", status, options);
    for (auto& slot : *page.mutable_slots()) *all.add_slots() = std::move(slot);
    request.set_page_token(page.next_page_token());
  } while (!request.page_token().empty());

  if (options.json) {
    PrintJson(all);
    return kExitOk;
  }
  Table table({"LABEL", "REQUIRES", "FILLED_BY", "X", "Y", "Z"});
  for (const auto& slot : all.slots()) {
    const auto& p = slot.pose().position();
    table.AddRow({slot.label(), JoinTags(slot.required_tags()), slot.filled_by().empty() ? "-" : slot.filled_by(),
                  FormatNumber(p.x()), FormatNumber(p.y()), FormatNumber(p.z())});
  }
  table.Print(std::cout);
  std::cout << all.slots_size() << " slots\n";
  return kExitOk;
}

int GetObject(const GlobalOptions& options, const std::string& id) {
  v1::GetObjectRequest request;
  request.set_id(id);
  v1::GetObjectResponse response;
  auto stub = v1::SceneService::NewStub(Channel(options));
  const grpc::Status status = stub->GetObject(CallContext(options).get(), request, &response);
  if (!status.ok()) return ReportFailure("scene get " + id, status, options);
  if (options.json) {
    PrintJson(response.object());
    return kExitOk;
  }
  const auto& object = response.object();
  const auto& p = object.pose().position();
  const auto& q = object.pose().orientation();
  const auto& s = object.size();
  Table table({"FIELD", "VALUE"});
  table.AddRow({"id", object.id()});
  table.AddRow({"kind", v1::ObjectKind_Name(object.kind())});
  table.AddRow({"tags", JoinTags(object.tags())});
  table.AddRow({"state", StateName(object.state())});
  table.AddRow({"slot", object.slot_label().empty() ? "-" : object.slot_label()});
  table.AddRow({"position", FormatNumber(p.x()) + " " + FormatNumber(p.y()) + " " + FormatNumber(p.z())});
  table.AddRow({"orientation (xyzw)", FormatNumber(q.x(), 4) + " " + FormatNumber(q.y(), 4) + " " +
                                          FormatNumber(q.z(), 4) + " " + FormatNumber(q.w(), 4)});
  table.AddRow({"size", FormatNumber(s.x()) + " " + FormatNumber(s.y()) + " " + FormatNumber(s.z())});
  table.Print(std::cout);
  return kExitOk;
}

}  // namespace

void AddSceneCommands(CLI::App& app, const GlobalOptions& options, int& exit_code) {
  CLI::App* scene = app.add_subcommand("scene", "read and edit the stored scene");
  scene->require_subcommand(1);

  CLI::App* import = scene->add_subcommand("import", "replace the stored scene with a scene file (JSON)");
  auto file = std::make_shared<std::string>();
  import->add_option("FILE", *file, "scene file, e.g. data/scenes/mosaic-50.json")->required();
  import->callback([&options, &exit_code, file] { exit_code = Import(options, *file); });

  auto tags = std::make_shared<std::vector<std::string>>();
  CLI::App* list = scene->add_subcommand("list", "list objects (in id order)");
  list->add_option("--tag", *tags, "only objects with this tag, KEY=VALUE (repeatable)");
  list->callback([&options, &exit_code, tags] { exit_code = ListObjects(options, *tags); });

  auto slot_tags = std::make_shared<std::vector<std::string>>();
  CLI::App* slots = scene->add_subcommand("slots", "list slots (in label order)");
  slots->add_option("--tag", *slot_tags, "only slots requiring this tag, KEY=VALUE (repeatable)");
  slots->callback([&options, &exit_code, slot_tags] { exit_code = ListSlots(options, *slot_tags); });

  auto id = std::make_shared<std::string>();
  CLI::App* get = scene->add_subcommand("get", "show one object");
  get->add_option("ID", *id, "object id, e.g. cube-blue-01")->required();
  get->callback([&options, &exit_code, id] { exit_code = GetObject(options, *id); });
}

}  // namespace tandem::client
