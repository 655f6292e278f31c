#include "server/scene_service.h"

#include "core/collision/collision_world.h"
#include "core/common/quote.h"
#include "core/model/scene_validation.h"
#include "core/robot/joint_vector.h"


#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "core/common/str_cat.h"
#include "core/model/scene_validation.h"
#include "server/grpc_status.h"
#include "proto/convert/json_files.h"
#include "proto/convert/scene_convert.h"

namespace tandem::server {

using convert::FromProto;
using convert::ToProto;
using convert::StateFilterFromProto;
namespace {

constexpr int kDefaultPageSize = 100;
constexpr int kMaxPageSize = 1000;
grpc::Status InvalidArgument(const std::string& message) { return {grpc::StatusCode::INVALID_ARGUMENT, message}; }

absl::StatusOr<int> PageSize(int requested) {
  if (requested < 0) return absl::InvalidArgumentError(StrCat("page_size: ", requested, " must be >= 0"));
  if (requested == 0) return kDefaultPageSize;
  return std::min(requested, kMaxPageSize);
}

// Page tokens are opaque to callers: the listing kind and the last key, web-safe base64.
std::string EncodePageToken(std::string_view listing, std::string_view last_key) {
  return absl::WebSafeBase64Escape(StrCat(listing, ":", last_key));
}

absl::StatusOr<std::string> DecodePageToken(std::string_view listing, const std::string& token) {
  if (token.empty()) return std::string();
  std::string decoded;
  const std::string prefix = StrCat(listing, ":");
  if (!absl::WebSafeBase64Unescape(token, &decoded) || !absl::StartsWith(decoded, prefix)) {
    return absl::InvalidArgumentError(
        StrCat("page_token: ", Quoted(token), " is not a page token of ", listing, "; pass next_page_token as given"));
  }
  return decoded.substr(prefix.size());
}

// A listing's page_size and page_token: the page's size and the key it starts after.
struct PageRequest {
  int limit = 0;
  std::string after;
};
absl::StatusOr<PageRequest> PageRequestOf(int page_size, const std::string& page_token, std::string_view listing) {
  auto limit = PageSize(page_size);
  if (!limit.ok()) return limit.status();
  auto after = DecodePageToken(listing, page_token);
  if (!after.ok()) return after.status();
  return PageRequest{*limit, *std::move(after)};
}

std::string JoinNames(const std::set<std::string>& names) {
  std::string joined;
  for (const auto& name : names) joined += (joined.empty() ? "" : ", ") + name;
  return joined;
}

// The update mask's paths as a set, each checked against the fields the resource allows to change.
absl::StatusOr<std::set<std::string>> MaskPaths(const google::protobuf::FieldMask& mask,
                                                const std::set<std::string>& updatable, std::string_view resource) {
  std::set<std::string> paths;
  for (int i = 0; i < mask.paths_size(); ++i) {
    if (!updatable.count(mask.paths(i))) {
      return absl::InvalidArgumentError(StrCat("update_mask.paths[", i, "]: \"", mask.paths(i),
                                                     "\" is not an updatable field of ", resource, " (",
                                                     JoinNames(updatable), ")"));
    }
    paths.insert(mask.paths(i));
  }
  return paths.empty() ? updatable : paths;
}

v1::WatchSceneResponse Change(v1::SceneChangeKind kind, std::string subject = {}) {
  v1::WatchSceneResponse change;
  change.set_kind(kind);
  change.set_subject(std::move(subject));
  return change;
}

}  // namespace

template <typename WriteFn, typename DescribeFn>
grpc::Status SceneService::WriteAndPublish(WriteFn&& write, DescribeFn&& describe) {
  std::lock_guard lock(write_mutex_);
  absl::StatusOr<std::int64_t> version = write();
  if (!version.ok()) return ToGrpcStatus(version.status());
  v1::WatchSceneResponse change = describe(*version);
  change.set_version(*version);
  changes_.Publish(change);
  return grpc::Status::OK;
}

template <typename T, typename UpdateFn, typename DescribeFn>
grpc::Status SceneService::UpdateAndPublish(UpdateFn&& update, DescribeFn&& describe) {
  T updated;
  return WriteAndPublish(
      [&]() -> absl::StatusOr<std::int64_t> {
        absl::StatusOr<std::pair<T, std::int64_t>> result = update();
        if (!result.ok()) return result.status();
        updated = std::move(result->first);
        return result->second;
      },
      [&](std::int64_t version) { return describe(updated, version); });
}

grpc::Status SceneService::ImportScene(grpc::ServerContext* context, const v1::ImportSceneRequest* request,
                                       v1::ImportSceneResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/ImportScene"); !denied.ok()) return denied;
  absl::StatusOr<model::Scene> converted;
  switch (request->source_case()) {
    case v1::ImportSceneRequest::kScene:
      converted = FromProto(request->scene());
      break;
    case v1::ImportSceneRequest::kSceneJson:
      converted = convert::SceneFromJson(request->scene_json(), "scene_json");
      break;
    case v1::ImportSceneRequest::SOURCE_NOT_SET:
      return InvalidArgument("source: set either scene or scene_json");
  }
  if (!converted.ok()) return ToGrpcStatus(converted.status());
  if (auto valid = collision::ValidateStorableScene(robot_, *converted); !valid.ok()) return ToGrpcStatus(valid);
  if (const std::size_t bytes = ToProto(*converted).ByteSizeLong(); bytes > max_scene_bytes_) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, StrCat("scene: ", bytes, " bytes; a stored scene holds at most ",
                                                         max_scene_bytes_, " (half of --max-message-bytes)")};
  }
  return WriteAndPublish([&] { return store_.ImportScene(*converted); },
                         [&](std::int64_t version) {
                           response->set_version(version);
                           response->set_object_count(static_cast<int>(converted->objects.size()));
                           response->set_slot_count(static_cast<int>(converted->slots.size()));
                           response->set_obstacle_count(static_cast<int>(converted->obstacles.size()));
                           return Change(v1::SCENE_CHANGE_KIND_IMPORTED);
                         });
}

grpc::Status SceneService::GetScene(grpc::ServerContext* context, const v1::GetSceneRequest*,
                                    v1::GetSceneResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/GetScene"); !denied.ok()) return denied;
  auto scene = store_.GetScene();
  if (!scene.ok()) return ToGrpcStatus(scene.status());
  *response->mutable_scene() = ToProto(*scene);
  return grpc::Status::OK;
}

grpc::Status SceneService::ListObjects(grpc::ServerContext* context, const v1::ListObjectsRequest* request,
                                       v1::ListObjectsResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/ListObjects"); !denied.ok()) return denied;
  db::ObjectQuery query;
  query.tags = FromProto(request->tags());
  if (auto s = model::ValidateTagFilter(query.tags, "tags"); !s.ok()) return ToGrpcStatus(s);
  auto state = StateFilterFromProto(request->state(), "state");
  if (!state.ok()) return ToGrpcStatus(state.status());
  query.state = *state;
  auto page_request = PageRequestOf(request->page_size(), request->page_token(), "objects");
  if (!page_request.ok()) return ToGrpcStatus(page_request.status());
  query.limit = page_request->limit;
  query.after_id = page_request->after;

  auto page = store_.ListObjects(query);
  if (!page.ok()) return ToGrpcStatus(page.status());
  for (const auto& object : page->items) *response->add_objects() = ToProto(object);
  if (page->more) response->set_next_page_token(EncodePageToken("objects", page->items.back().id));
  return grpc::Status::OK;
}

grpc::Status SceneService::GetObject(grpc::ServerContext* context, const v1::GetObjectRequest* request,
                                     v1::GetObjectResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/GetObject"); !denied.ok()) return denied;
  if (auto s = model::ValidateId(request->id(), "id"); !s.ok()) return ToGrpcStatus(s);
  auto object = store_.GetObject(request->id());
  if (!object.ok()) return ToGrpcStatus(object.status());
  *response->mutable_object() = ToProto(*object);
  return grpc::Status::OK;
}

grpc::Status SceneService::CreateObject(grpc::ServerContext* context, const v1::CreateObjectRequest* request,
                                        v1::CreateObjectResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/CreateObject"); !denied.ok()) return denied;
  auto object = FromProto(request->object(), "object");
  if (!object.ok()) return ToGrpcStatus(object.status());
  {
    auto stored = store_.GetScene();
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    if (grpc::Status fits = CheckSceneGrowth(*stored, request->object().ByteSizeLong()); !fits.ok()) return fits;
    // Against the robot's links and the obstacles; another object of that id is the store's ALREADY_EXISTS.
    model::Scene with_it;
    with_it.obstacles = std::move(stored->obstacles);
    with_it.objects = {*object};
    if (auto ids = collision::CheckEntityIds(robot_, with_it); !ids.ok()) return ToGrpcStatus(ids);
  }
  return WriteAndPublish([&] { return store_.CreateObject(*object); },
                         [&](std::int64_t version) {
                           *response->mutable_object() = ToProto(*object);
                           response->set_version(version);
                           auto change = Change(v1::SCENE_CHANGE_KIND_OBJECT_CREATED, object->id);
                           *change.mutable_object() = response->object();
                           return change;
                         });
}

grpc::Status SceneService::UpdateObject(grpc::ServerContext* context, const v1::UpdateObjectRequest* request,
                                        v1::UpdateObjectResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/UpdateObject"); !denied.ok()) return denied;
  const std::string& id = request->object().id();
  if (auto s = model::ValidateId(id, "object.id"); !s.ok()) return ToGrpcStatus(s);
  auto paths = MaskPaths(request->update_mask(), {"kind", "tags", "pose", "size", "state", "slot_label"}, "Object");
  if (!paths.ok()) return ToGrpcStatus(paths.status());
  // An operator reports what moves in the cell (where a cube is, whether it is held or placed); what a
  // cube is (its kind, tags, size) is the scene's definition, an admin's to edit.
  if (access_.RoleOf(*context) < Role::kAdmin) {
    for (const char* defining : {"kind", "tags", "size"}) {
      if (paths->count(defining)) {
        return {grpc::StatusCode::PERMISSION_DENIED,
                StrCat("update_mask: \"", defining, "\" edits the scene and needs the role admin; an operator may ",
                       "update pose, state and slot_label", request->update_mask().paths_size() == 0 ? " (name them in update_mask)" : "")};
      }
    }
  }
  auto given = FromProto(request->object(), "object");
  if (!given.ok()) return ToGrpcStatus(given.status());
  if (grpc::Status fits = CheckSceneGrowth(request->object().ByteSizeLong()); !fits.ok()) return fits;
  auto apply_mask = [&](model::Object& object) {
    if (paths->count("kind")) object.kind = given->kind;
    if (paths->count("tags")) object.tags = given->tags;
    if (paths->count("pose")) object.pose = given->pose;
    if (paths->count("size")) object.size = given->size;
    if (paths->count("state")) object.state = given->state;
    if (paths->count("slot_label")) object.slot_label = given->slot_label;
    return absl::OkStatus();
  };
  return UpdateAndPublish<model::Object>(
      [&] { return store_.UpdateObject(id, apply_mask); },
      [&](const model::Object& updated, std::int64_t version) {
        *response->mutable_object() = ToProto(updated);
        response->set_version(version);
        auto change = Change(v1::SCENE_CHANGE_KIND_OBJECT_UPDATED, id);
        *change.mutable_object() = response->object();
        return change;
      });
}

grpc::Status SceneService::DeleteObject(grpc::ServerContext* context, const v1::DeleteObjectRequest* request,
                                        v1::DeleteObjectResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/DeleteObject"); !denied.ok()) return denied;
  if (auto s = model::ValidateId(request->id(), "id"); !s.ok()) return ToGrpcStatus(s);
  return WriteAndPublish([&] { return store_.DeleteObject(request->id()); },
                         [&](std::int64_t version) {
                           response->set_version(version);
                           return Change(v1::SCENE_CHANGE_KIND_OBJECT_DELETED, request->id());
                         });
}

grpc::Status SceneService::ListSlots(grpc::ServerContext* context, const v1::ListSlotsRequest* request,
                                     v1::ListSlotsResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/ListSlots"); !denied.ok()) return denied;
  db::SlotQuery query;
  query.required_tags = FromProto(request->required_tags());
  if (auto s = model::ValidateTagFilter(query.required_tags, "required_tags"); !s.ok()) return ToGrpcStatus(s);
  auto page_request = PageRequestOf(request->page_size(), request->page_token(), "slots");
  if (!page_request.ok()) return ToGrpcStatus(page_request.status());
  query.limit = page_request->limit;
  query.after_label = page_request->after;

  auto page = store_.ListSlots(query);
  if (!page.ok()) return ToGrpcStatus(page.status());
  for (const auto& slot : page->items) *response->add_slots() = ToProto(slot);
  if (page->more) response->set_next_page_token(EncodePageToken("slots", page->items.back().label));
  return grpc::Status::OK;
}

grpc::Status SceneService::GetSlot(grpc::ServerContext* context, const v1::GetSlotRequest* request,
                                   v1::GetSlotResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/GetSlot"); !denied.ok()) return denied;
  if (auto s = model::ValidateSlotLabel(request->label(), "label"); !s.ok()) return ToGrpcStatus(s);
  auto slot = store_.GetSlot(request->label());
  if (!slot.ok()) return ToGrpcStatus(slot.status());
  *response->mutable_slot() = ToProto(*slot);
  return grpc::Status::OK;
}

grpc::Status SceneService::CreateSlot(grpc::ServerContext* context, const v1::CreateSlotRequest* request,
                                      v1::CreateSlotResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/CreateSlot"); !denied.ok()) return denied;
  const model::Slot slot = FromProto(request->slot());
  if (grpc::Status fits = CheckSceneGrowth(request->slot().ByteSizeLong()); !fits.ok()) return fits;
  return WriteAndPublish([&] { return store_.CreateSlot(slot); },
                         [&](std::int64_t version) {
                           *response->mutable_slot() = ToProto(slot);
                           response->set_version(version);
                           auto change = Change(v1::SCENE_CHANGE_KIND_SLOT_CREATED, slot.label);
                           *change.mutable_slot() = response->slot();
                           return change;
                         });
}

grpc::Status SceneService::UpdateSlot(grpc::ServerContext* context, const v1::UpdateSlotRequest* request,
                                      v1::UpdateSlotResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/UpdateSlot"); !denied.ok()) return denied;
  const std::string& label = request->slot().label();
  if (auto s = model::ValidateSlotLabel(label, "slot.label"); !s.ok()) return ToGrpcStatus(s);
  auto paths = MaskPaths(request->update_mask(), {"pose", "required_tags"}, "Slot");
  if (!paths.ok()) return ToGrpcStatus(paths.status());
  const model::Slot given = FromProto(request->slot());
  if (grpc::Status fits = CheckSceneGrowth(request->slot().ByteSizeLong()); !fits.ok()) return fits;
  auto apply_mask = [&](model::Slot& slot) {
    if (paths->count("pose")) slot.pose = given.pose;
    if (paths->count("required_tags")) slot.required_tags = given.required_tags;
    return absl::OkStatus();
  };
  return UpdateAndPublish<model::Slot>(
      [&] { return store_.UpdateSlot(label, apply_mask); },
      [&](const model::Slot& updated, std::int64_t version) {
        *response->mutable_slot() = ToProto(updated);
        response->set_version(version);
        auto change = Change(v1::SCENE_CHANGE_KIND_SLOT_UPDATED, label);
        *change.mutable_slot() = response->slot();
        return change;
      });
}

grpc::Status SceneService::DeleteSlot(grpc::ServerContext* context, const v1::DeleteSlotRequest* request,
                                      v1::DeleteSlotResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/DeleteSlot"); !denied.ok()) return denied;
  if (auto s = model::ValidateSlotLabel(request->label(), "label"); !s.ok()) return ToGrpcStatus(s);
  return WriteAndPublish([&] { return store_.DeleteSlot(request->label()); },
                         [&](std::int64_t version) {
                           response->set_version(version);
                           return Change(v1::SCENE_CHANGE_KIND_SLOT_DELETED, request->label());
                         });
}

grpc::Status SceneService::SetRobotConfiguration(grpc::ServerContext* context,
                                                 const v1::SetRobotConfigurationRequest* request,
                                                 v1::SetRobotConfigurationResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/SetRobotConfiguration"); !denied.ok()) return denied;
  const model::RobotConfiguration robot = FromProto(request->configuration());
  if (auto valid = model::ValidateRobotConfiguration(robot, "configuration"); !valid.ok()) return ToGrpcStatus(valid);
  if (auto q = robot::JointVector(robot_, robot, "configuration"); !q.ok()) return ToGrpcStatus(q.status());
  return WriteAndPublish([&] { return store_.SetRobotConfiguration(robot); },
                         [&](std::int64_t version) {
                           response->set_version(version);
                           auto change = Change(v1::SCENE_CHANGE_KIND_ROBOT_MOVED);
                           *change.mutable_robot() = request->configuration();
                           return change;
                         });
}

grpc::Status SceneService::SetHumanState(grpc::ServerContext* context, const v1::SetHumanStateRequest* request,
                                         v1::SetHumanStateResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/SetHumanState"); !denied.ok()) return denied;
  const model::HumanState human = FromProto(request->human());
  return WriteAndPublish([&] { return store_.SetHumanState(human); },
                         [&](std::int64_t version) {
                           response->set_version(version);
                           auto change = Change(v1::SCENE_CHANGE_KIND_HUMAN_MOVED);
                           *change.mutable_human() = ToProto(human);
                           return change;
                         });
}

grpc::ServerWriteReactor<v1::WatchSceneResponse>* SceneService::WatchScene(grpc::CallbackServerContext* context,
                                                                          const v1::WatchSceneRequest*) {
  // A refused stream is a reactor that finishes at once.
  class Refused final : public grpc::ServerWriteReactor<v1::WatchSceneResponse> {
   public:
    explicit Refused(grpc::Status status) { Finish(std::move(status)); }
    void OnDone() override { delete this; }
  };
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/WatchScene"); !denied.ok()) return new Refused(denied);
  if (!watchers_.TryAdd()) {
    return new Refused({grpc::StatusCode::RESOURCE_EXHAUSTED,
                        StrCat("at most ", watchers_.max(),
                               " WatchScene streams may be open at once (--max-watchers); close one and retry")});
  }
  return new SceneWatchReactor(changes_, watchers_);
}

grpc::Status SceneService::CheckSceneGrowth(std::size_t added_bytes) {
  auto scene = store_.GetScene();
  if (!scene.ok()) return ToGrpcStatus(scene.status());
  return CheckSceneGrowth(*scene, added_bytes);
}

grpc::Status SceneService::CheckSceneGrowth(const model::Scene& scene, std::size_t added_bytes) const {
  // An update counts its new item whole, as if nothing were replaced: conservative, and writes are rare.
  const std::size_t stored = ToProto(scene).ByteSizeLong();
  if (stored + added_bytes <= max_scene_bytes_) return grpc::Status::OK;
  return {grpc::StatusCode::RESOURCE_EXHAUSTED,
          StrCat("the stored scene (", stored, " bytes) would outgrow ", max_scene_bytes_,
                 " bytes (half of --max-message-bytes) with ", added_bytes, " more; delete objects or slots first")};
}

grpc::Status SceneService::BackupDatabase(grpc::ServerContext* context, const v1::BackupDatabaseRequest*,
                                          grpc::ServerWriter<v1::BackupDatabaseResponse>* writer) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.SceneService/BackupDatabase"); !denied.ok()) return denied;
  std::unique_lock one_at_a_time(backup_mutex_, std::try_to_lock);
  if (!one_at_a_time.owns_lock()) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, "a backup is already being taken; retry when it is done"};
  }
  // The copy is made beside the database, on its volume (the one place the server is sure to write), and
  // removed when the call ends, whatever way it ends.
  static std::atomic<int> counter{0};
  const std::string copy_path = StrCat(store_.path(), ".backup-", ::getpid(), "-", ++counter);
  struct RemoveCopy {
    const std::string& path;
    ~RemoveCopy() {
      std::error_code ignored;
      std::filesystem::remove(path, ignored);
      std::filesystem::remove(path + "-journal", ignored);
    }
  } remove_copy{copy_path};
  std::filesystem::remove(copy_path);
  auto version = store_.Backup(copy_path);
  if (!version.ok()) return ToGrpcStatus(version.status());
  std::ifstream in(copy_path, std::ios::binary);
  std::error_code size_error;
  const auto size = std::filesystem::file_size(copy_path, size_error);
  if (!in || size_error) return {grpc::StatusCode::UNAVAILABLE, StrCat("cannot read the backup copy ", copy_path)};
  constexpr std::size_t kChunkBytes = 1 << 20;
  std::string chunk(kChunkBytes, '\0');
  bool first = true;
  std::uintmax_t sent = 0;
  while (sent < size || first) {
    if (context->IsCancelled()) return {grpc::StatusCode::CANCELLED, "backup cancelled by the caller"};
    in.read(chunk.data(), static_cast<std::streamsize>(std::min<std::uintmax_t>(kChunkBytes, size - sent)));
    const auto got = static_cast<std::size_t>(in.gcount());
    if (got == 0 && sent < size) return {grpc::StatusCode::UNAVAILABLE, "the backup copy ended early"};
    v1::BackupDatabaseResponse response;
    response.set_data(chunk.data(), got);
    if (first) {
      response.set_scene_version(*version);
      response.set_total_bytes(static_cast<std::int64_t>(size));
    }
    if (!writer->Write(response)) return {grpc::StatusCode::CANCELLED, "the caller went away during the backup"};
    sent += got;
    first = false;
  }
  spdlog::info("backup of scene version {} ({} bytes) sent", *version, size);
  return grpc::Status::OK;
}

absl::Status SceneService::RecordTasksDone(const std::vector<db::TaskDoneInScene>& done,
                                          const std::function<absl::Status(SQLite::Database&)>& also) {
  std::lock_guard lock(write_mutex_);
  auto recorded = store_.RecordTasksDone(done, also);
  if (!recorded.ok()) return recorded.status();
  const auto& [placed, version] = *recorded;
  for (size_t i = 0; i < placed.size(); ++i) {
    auto change = Change(v1::SCENE_CHANGE_KIND_OBJECT_UPDATED, placed[i].id);
    *change.mutable_object() = ToProto(placed[i]);
    change.set_version(version);
    changes_.Publish(change);
    if (!done[i].robot) continue;
    auto moved = Change(v1::SCENE_CHANGE_KIND_ROBOT_MOVED);
    *moved.mutable_robot() = ToProto(*done[i].robot);
    moved.set_version(version);
    changes_.Publish(moved);
  }
  return absl::OkStatus();
}

absl::Status SceneService::RecordObjectState(const std::string& object_id, model::ObjectState from,
                                             model::ObjectState to) {
  auto change_state = [&](model::Object& object) {
    if (object.state != from) {
      return absl::FailedPreconditionError(
          StrCat("object ", Quoted(object_id), " is ", model::ToString(object.state), ", not ", model::ToString(from)));
    }
    object.state = to;
    return absl::OkStatus();
  };
  const grpc::Status status =
      UpdateAndPublish<model::Object>([&] { return store_.UpdateObject(object_id, change_state); },
                                      [&](const model::Object& updated, std::int64_t) {
                                        auto change = Change(v1::SCENE_CHANGE_KIND_OBJECT_UPDATED, object_id);
                                        *change.mutable_object() = ToProto(updated);
                                        return change;
                                      });
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

absl::Status SceneService::RecordRobotConfiguration(const model::RobotConfiguration& robot) {
  const grpc::Status status = WriteAndPublish([&] { return store_.SetRobotConfiguration(robot); },
                                              [&](std::int64_t) {
                                                auto change = Change(v1::SCENE_CHANGE_KIND_ROBOT_MOVED);
                                                *change.mutable_robot() = ToProto(robot);
                                                return change;
                                              });
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

}  // namespace tandem::server
