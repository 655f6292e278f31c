#pragma once
// SceneService: the gRPC face of the scene store. Validates requests (messages name the field and the
// value), writes through SceneStore, and publishes every committed change to WatchScene streams.

#include <atomic>
#include <mutex>

#include "core/robot/robot_model.h"
#include "db/scene_store.h"
#include "server/access_control.h"
#include "server/scene_change_hub.h"
#include "server/scene_watch.h"
#include "tandem/v1/scene.grpc.pb.h"

namespace tandem::server {

// WatchScene runs on the callback API (no thread per stream); the rest are synchronous handlers.
class SceneService final : public v1::SceneService::WithCallbackMethod_WatchScene<v1::SceneService::Service> {
 public:
  // The default cap on open WatchScene streams (--max-watchers).
  static constexpr int kDefaultMaxWatchers = 256;
  // The largest stored scene, in its message's bytes: GetScene and WatchScene must be able to send it (the
  // server passes half of --max-message-bytes).
  static constexpr std::size_t kDefaultMaxSceneBytes = 8 << 20;

  // A stored robot configuration must fit `robot` (its joint names, within its limits).
  SceneService(db::SceneStore& store, SceneChangeHub& changes, const robot::RobotModel& robot,
               const AccessControl& access, int max_watchers = kDefaultMaxWatchers,
               std::size_t max_scene_bytes = kDefaultMaxSceneBytes)
      : access_(access),
        store_(store),
        changes_(changes),
        robot_(robot),
        max_scene_bytes_(max_scene_bytes),
        watchers_(max_watchers) {}

  grpc::Status ImportScene(grpc::ServerContext* context, const v1::ImportSceneRequest* request,
                           v1::ImportSceneResponse* response) override;
  grpc::Status GetScene(grpc::ServerContext* context, const v1::GetSceneRequest* request,
                        v1::GetSceneResponse* response) override;
  grpc::Status ListObjects(grpc::ServerContext* context, const v1::ListObjectsRequest* request,
                           v1::ListObjectsResponse* response) override;
  grpc::Status GetObject(grpc::ServerContext* context, const v1::GetObjectRequest* request,
                         v1::GetObjectResponse* response) override;
  grpc::Status CreateObject(grpc::ServerContext* context, const v1::CreateObjectRequest* request,
                            v1::CreateObjectResponse* response) override;
  grpc::Status UpdateObject(grpc::ServerContext* context, const v1::UpdateObjectRequest* request,
                            v1::UpdateObjectResponse* response) override;
  grpc::Status DeleteObject(grpc::ServerContext* context, const v1::DeleteObjectRequest* request,
                            v1::DeleteObjectResponse* response) override;
  grpc::Status ListSlots(grpc::ServerContext* context, const v1::ListSlotsRequest* request,
                         v1::ListSlotsResponse* response) override;
  grpc::Status GetSlot(grpc::ServerContext* context, const v1::GetSlotRequest* request,
                       v1::GetSlotResponse* response) override;
  grpc::Status CreateSlot(grpc::ServerContext* context, const v1::CreateSlotRequest* request,
                          v1::CreateSlotResponse* response) override;
  grpc::Status UpdateSlot(grpc::ServerContext* context, const v1::UpdateSlotRequest* request,
                          v1::UpdateSlotResponse* response) override;
  grpc::Status DeleteSlot(grpc::ServerContext* context, const v1::DeleteSlotRequest* request,
                          v1::DeleteSlotResponse* response) override;
  grpc::Status SetRobotConfiguration(grpc::ServerContext* context, const v1::SetRobotConfigurationRequest* request,
                                     v1::SetRobotConfigurationResponse* response) override;
  grpc::Status SetHumanState(grpc::ServerContext* context, const v1::SetHumanStateRequest* request,
                             v1::SetHumanStateResponse* response) override;
  grpc::ServerWriteReactor<v1::WatchSceneResponse>* WatchScene(grpc::CallbackServerContext* context,
                                                              const v1::WatchSceneRequest* request) override;

  grpc::Status BackupDatabase(grpc::ServerContext* context, const v1::BackupDatabaseRequest* request,
                              grpc::ServerWriter<v1::BackupDatabaseResponse>* writer) override;

  // Open WatchScene streams (for the metrics).
  int open_watchers() const { return watchers_.open(); }

  // Writes of the executive, published to WatchScene like the RPCs' own. Finished tasks' cubes placed in
  // their slots (the slot's pose, state placed) and the robot's configuration after them, committed with
  // `also` (the execution's progress) in one transaction (db::SceneStore::RecordTasksDone); the robot's
  // configuration alone. The store's errors as they come.
  absl::Status RecordTasksDone(const std::vector<db::TaskDoneInScene>& done,
                               const std::function<absl::Status(SQLite::Database&)>& also);
  absl::Status RecordRobotConfiguration(const model::RobotConfiguration& robot);
  // An object's state changed from `from` to `to` (a robot's cube GRASPED when its action starts, FREE
  // again when the action stops short); FAILED_PRECONDITION when it is not in state `from`.
  absl::Status RecordObjectState(const std::string& object_id, model::ObjectState from, model::ObjectState to);

 private:
  // Runs a store write and publishes its change while holding write_mutex_, so that watchers see changes
  // in version order. `write` returns the new version or an error; `describe` fills in the change.
  template <typename WriteFn, typename DescribeFn>
  grpc::Status WriteAndPublish(WriteFn&& write, DescribeFn&& describe);
  // WriteAndPublish of a store update that returns (the updated item, the new version); `describe` gets both.
  template <typename T, typename UpdateFn, typename DescribeFn>
  grpc::Status UpdateAndPublish(UpdateFn&& update, DescribeFn&& describe);

  // RESOURCE_EXHAUSTED naming the cap when the stored scene plus `added_bytes` would outgrow it; the first
  // reads the stored scene, the second is given it.
  grpc::Status CheckSceneGrowth(std::size_t added_bytes);
  grpc::Status CheckSceneGrowth(const model::Scene& stored, std::size_t added_bytes) const;

  const AccessControl& access_;
  db::SceneStore& store_;
  SceneChangeHub& changes_;
  const robot::RobotModel& robot_;
  const std::size_t max_scene_bytes_;
  std::mutex write_mutex_;
  std::mutex backup_mutex_;  // one backup at a time
  WatcherCount watchers_;
};

}  // namespace tandem::server
