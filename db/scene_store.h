#pragma once
// SceneStore: the cell's scene in one SQLite file. Every write runs in one IMMEDIATE transaction that also
// bumps the scene version, so a change is either committed whole or not at all. Statements are always
// parameterized. Thread-safe: calls are serialized on one connection (the scene is small and writes are
// rare next to planning; a second process may read the file concurrently thanks to WAL).

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "SQLiteCpp/Database.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/model/scene.h"

namespace tandem::db {

// Which objects ListObjects returns, and from where (keyset pagination by id).
struct ObjectQuery {
  model::Tags tags;                                         // objects carrying all of these
  model::ObjectState state = model::ObjectState::kUnspecified;  // any state when unspecified
  std::string after_id;                                     // only ids greater than this
  int limit = 100;
};

struct SlotQuery {
  model::Tags required_tags;  // slots requiring all of these
  std::string after_label;    // only labels greater than this
  int limit = 100;
};

// One page of a listing; `more` is true when further rows follow the last one.
// The scene's share of a finished mosaic task: its cube placed in its slot (at the slot's pose), and where
// the robot's action left it, when a robot did the task.
struct TaskDoneInScene {
  std::string object_id;
  std::string slot_label;
  std::optional<model::RobotConfiguration> robot;
};

template <typename T>
struct Page {
  std::vector<T> items;
  bool more = false;
};

class SceneStore {
 public:
  // Opens (creating if needed) the database at `path` and migrates it to the latest schema. Sets WAL,
  // foreign_keys, busy_timeout and synchronous=FULL on the connection.
  static absl::StatusOr<std::unique_ptr<SceneStore>> Open(const std::string& path);

  SceneStore(const SceneStore&) = delete;
  SceneStore& operator=(const SceneStore&) = delete;

  // OK when a write could be committed now: the probe's row is rewritten (4 KB, committed and synced) on
  // a connection of its own. UNAVAILABLE naming the cause (another process holding the write lock longer
  // than 0.5 s, a read-only or full volume, an I/O error) otherwise. Never waits behind reads or writes.
  absl::Status CheckWritable();

  // The current scene version: 0 for a new database, +1 per committed change.
  absl::StatusOr<std::int64_t> Version() const;

  // Writes a consistent copy of the whole database (every table) to a new file `destination` with
  // SQLite's online backup, in one step; returns the scene version it holds. The copy is a plain
  // rollback-journal database that opens as it is. UNAVAILABLE naming the cause when it cannot be written.
  absl::StatusOr<std::int64_t> Backup(const std::string& destination);

  // The database file's path.
  const std::string& path() const { return database_->getFilename(); }

  // Replaces the whole scene after validating it; returns the new version. On any failure the stored
  // scene is exactly as it was.
  absl::StatusOr<std::int64_t> ImportScene(const model::Scene& scene);
  absl::StatusOr<model::Scene> GetScene() const;

  absl::StatusOr<Page<model::Object>> ListObjects(const ObjectQuery& query) const;
  absl::StatusOr<model::Object> GetObject(const std::string& id) const;
  // ALREADY_EXISTS for a taken id; INVALID_ARGUMENT for an unknown or already filled slot.
  absl::StatusOr<std::int64_t> CreateObject(const model::Object& object);
  // Reads the object, lets `mutate` change it (e.g. apply a field mask), validates and writes it back, all
  // in one transaction. The id cannot change.
  absl::StatusOr<std::pair<model::Object, std::int64_t>> UpdateObject(
      const std::string& id, const std::function<absl::Status(model::Object&)>& mutate);
  absl::StatusOr<std::int64_t> DeleteObject(const std::string& id);

  absl::StatusOr<Page<model::Slot>> ListSlots(const SlotQuery& query) const;
  absl::StatusOr<model::Slot> GetSlot(const std::string& label) const;
  absl::StatusOr<std::int64_t> CreateSlot(const model::Slot& slot);
  // As UpdateObject; filled_by is derived from the objects and cannot be changed here.
  absl::StatusOr<std::pair<model::Slot, std::int64_t>> UpdateSlot(
      const std::string& label, const std::function<absl::Status(model::Slot&)>& mutate);
  // FAILED_PRECONDITION while an object is placed in the slot.
  absl::StatusOr<std::int64_t> DeleteSlot(const std::string& label);

  absl::StatusOr<std::int64_t> SetRobotConfiguration(const model::RobotConfiguration& robot);

  // Records `done` in the scene and runs `also` on the same connection, in one transaction: both are
  // committed or neither (an execution's event and its scene effect, ExecutionStore::WriteUpdate). Returns
  // the objects as placed and the new version. Validates as UpdateObject does: the slot must exist and be
  // free, the object must exist.
  absl::StatusOr<std::pair<std::vector<model::Object>, std::int64_t>> RecordTasksDone(
      const std::vector<TaskDoneInScene>& done, const std::function<absl::Status(SQLite::Database&)>& also);
  absl::StatusOr<std::int64_t> SetHumanState(const model::HumanState& human);

 private:
  SceneStore(std::unique_ptr<SQLite::Database> database, std::unique_ptr<SQLite::Database> reader,
             std::unique_ptr<SQLite::Database> prober);

  // Runs `body` in one IMMEDIATE transaction, bumps the version and commits; rolls back when `body`
  // fails or throws. Returns the new version.
  absl::StatusOr<std::int64_t> Write(const std::function<absl::Status()>& body);

  std::mutex mutex_;  // writes, on database_
  std::unique_ptr<SQLite::Database> database_;
  // Reads, on reader_, and snapshot_ (a cache of the last scene read): mutable, as reading changes neither.
  mutable std::mutex read_mutex_;
  std::unique_ptr<SQLite::Database> reader_;
  std::mutex probe_mutex_;  // CheckWritable, on prober_
  std::unique_ptr<SQLite::Database> prober_;
  // The scene as GetScene() last read it: the version (bumped by every committed change, whoever made
  // it) says whether it is still the stored one, which saves reading every row and tag again.
  mutable std::optional<model::Scene> snapshot_;
};

}  // namespace tandem::db
