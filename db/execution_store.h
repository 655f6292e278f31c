#pragma once
// ExecutionStore: executions and their event histories in the scene database (schema migration 2). Every
// write is one transaction with synchronous=FULL, so an event the server acknowledged survives a crash.
// The execution's snapshot is the server's own serialization, stored as it is given. Thread-safe (one
// connection, calls serialized); open it after SceneStore::Open has migrated the file.

#include <cstdint>
#include <map>
#include <optional>
#include <utility>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "SQLiteCpp/Database.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace tandem::db {

// Life cycle states as stored: "running", "succeeded", "failed", "cancelled", "interrupted".
struct StoredExecution {
  std::string id;
  std::string state;
  std::string snapshot;
  // What started it (the server's serialization of the request), for a resume; empty for one stored before
  // migration 8. Written by Create only.
  std::string request;
};

struct StoredExecutionEvent {
  double time_s = 0.0;
  std::string kind;
  std::string task_id;
  std::string worker_id;
  std::string detail;
};

class ExecutionStore {
 public:
  static absl::StatusOr<std::unique_ptr<ExecutionStore>> Open(const std::string& path);

  // ALREADY_EXISTS for a taken id.
  absl::Status Create(const StoredExecution& execution);
  // Replaces state and snapshot and appends `events` as the history's entries from `first_index` on, in one
  // transaction. NOT_FOUND for an unknown id.
  absl::Status Update(const StoredExecution& execution, std::int64_t first_index,
                      const std::vector<StoredExecutionEvent>& events);
  // Update's writes on `database` inside a transaction the caller holds (SceneStore::RecordTasksDone, so
  // that an event and its scene effect commit together). Throws SQLite::Exception as SQLiteCpp does.
  static absl::Status WriteUpdate(SQLite::Database& database, const StoredExecution& execution,
                                  std::int64_t first_index, const std::vector<StoredExecutionEvent>& events);
  // Every execution still stored as running becomes interrupted (a server that stopped while they ran);
  // returns their ids.
  absl::StatusOr<std::vector<std::string>> MarkRunningInterrupted();
  // Newest first.
  absl::StatusOr<std::vector<StoredExecution>> List() const;
  absl::StatusOr<StoredExecution> Get(const std::string& id) const;
  absl::StatusOr<std::vector<StoredExecutionEvent>> Events(const std::string& id) const;

  // What a finished task took. INVALID_ARGUMENT for a negative or non-finite duration.
  absl::Status RecordTaskDuration(const std::string& worker_id, const std::string& task_id, double duration_s,
                                  const std::string& execution_id);
  // The latest `per_task` durations of every (worker, task) observed, oldest first.
  absl::StatusOr<std::map<std::pair<std::string, std::string>, std::vector<double>>> TaskDurations(int per_task = 50) const;

  // Stores the duration estimate of the scene content `digest` names (replacing one of the same digest),
  // keeping the newest `keep` estimates only.
  absl::Status PutDurationEstimate(const std::string& digest, const std::string& estimate, int keep = 8);
  // The estimate stored for `digest`; nullopt when there is none.
  absl::StatusOr<std::optional<std::string>> GetDurationEstimate(const std::string& digest) const;

 private:
  explicit ExecutionStore(std::unique_ptr<SQLite::Database> database) : database_(std::move(database)) {}

  mutable std::mutex mutex_;  // every call, reads too: one connection
  std::unique_ptr<SQLite::Database> database_;
};

}  // namespace tandem::db
