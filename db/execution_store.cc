#include "db/execution_store.h"

#include <algorithm>
#include <cmath>

#include "SQLiteCpp/Exception.h"
#include "SQLiteCpp/Statement.h"
#include "SQLiteCpp/Transaction.h"
#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::db {
namespace {

constexpr int kBusyTimeoutMs = 5000;

absl::Status Unavailable(const char* what, const SQLite::Exception& e) {
  return absl::UnavailableError(StrCat("execution store: ", what, ": ", e.what()));
}

StoredExecution Row(SQLite::Statement& query) {
  return {query.getColumn(0).getString(), query.getColumn(1).getString(), query.getColumn(2).getString(),
          query.getColumn(3).getString()};
}

}  // namespace

absl::StatusOr<std::unique_ptr<ExecutionStore>> ExecutionStore::Open(const std::string& path) {
  try {
    auto database = std::make_unique<SQLite::Database>(path, SQLite::OPEN_READWRITE | SQLite::OPEN_FULLMUTEX);
    database->setBusyTimeout(kBusyTimeoutMs);
    database->exec("PRAGMA foreign_keys = ON");
    database->exec("PRAGMA synchronous = FULL");
    return std::unique_ptr<ExecutionStore>(new ExecutionStore(std::move(database)));
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot open the database", e);
  }
}

absl::Status ExecutionStore::Create(const StoredExecution& execution) {
  std::lock_guard lock(mutex_);
  try {
    SQLite::Statement exists(*database_, "SELECT 1 FROM executions WHERE id = ?");
    exists.bind(1, execution.id);
    if (exists.executeStep()) return absl::AlreadyExistsError(StrCat("execution ", execution.id, " already exists"));
    SQLite::Statement insert(*database_, "INSERT INTO executions (id, state, snapshot, request) VALUES (?, ?, ?, ?)");
    insert.bind(1, execution.id);
    insert.bind(2, execution.state);
    insert.bind(3, execution.snapshot);
    insert.bind(4, execution.request);
    insert.exec();
    return absl::OkStatus();
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot store a new execution", e);
  }
}

absl::Status ExecutionStore::WriteUpdate(SQLite::Database& database, const StoredExecution& execution,
                                         std::int64_t first_index, const std::vector<StoredExecutionEvent>& events) {
  SQLite::Statement update(database, "UPDATE executions SET state = ?, snapshot = ? WHERE id = ?");
  update.bind(1, execution.state);
  update.bind(2, execution.snapshot);
  update.bind(3, execution.id);
  if (update.exec() == 0) return absl::NotFoundError(StrCat("execution ", execution.id, " not found"));
  SQLite::Statement insert(database,
                           "INSERT INTO execution_events (execution_id, event_index, time_s, kind, task_id, worker_id, "
                           "detail) VALUES (?, ?, ?, ?, ?, ?, ?)");
  for (size_t i = 0; i < events.size(); ++i) {
    insert.bind(1, execution.id);
    insert.bind(2, static_cast<std::int64_t>(first_index + static_cast<std::int64_t>(i)));
    insert.bind(3, events[i].time_s);
    insert.bind(4, events[i].kind);
    insert.bind(5, events[i].task_id);
    insert.bind(6, events[i].worker_id);
    insert.bind(7, events[i].detail);
    insert.exec();
    insert.reset();
  }
  return absl::OkStatus();
}

absl::Status ExecutionStore::Update(const StoredExecution& execution, std::int64_t first_index,
                                    const std::vector<StoredExecutionEvent>& events) {
  std::lock_guard lock(mutex_);
  try {
    SQLite::Transaction transaction(*database_);
    if (auto written = WriteUpdate(*database_, execution, first_index, events); !written.ok()) return written;
    transaction.commit();
    return absl::OkStatus();
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot store an execution's progress", e);
  }
}

absl::StatusOr<std::vector<std::string>> ExecutionStore::MarkRunningInterrupted() {
  std::lock_guard lock(mutex_);
  try {
    SQLite::Transaction transaction(*database_);
    std::vector<std::string> ids;
    SQLite::Statement running(*database_, "SELECT id FROM executions WHERE state = 'running'");
    while (running.executeStep()) ids.push_back(running.getColumn(0).getString());
    database_->exec("UPDATE executions SET state = 'interrupted' WHERE state = 'running'");
    transaction.commit();
    return ids;
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot mark interrupted executions", e);
  }
}

absl::StatusOr<std::vector<StoredExecution>> ExecutionStore::List() const {
  std::lock_guard lock(mutex_);
  try {
    std::vector<StoredExecution> executions;
    SQLite::Statement query(*database_, "SELECT id, state, snapshot, request FROM executions ORDER BY seq DESC");
    while (query.executeStep()) executions.push_back(Row(query));
    return executions;
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot list executions", e);
  }
}

absl::StatusOr<StoredExecution> ExecutionStore::Get(const std::string& id) const {
  std::lock_guard lock(mutex_);
  try {
    SQLite::Statement query(*database_, "SELECT id, state, snapshot, request FROM executions WHERE id = ?");
    query.bind(1, id);
    if (!query.executeStep()) return absl::NotFoundError(StrCat("execution ", Quoted(id), " not found"));
    return Row(query);
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot read an execution", e);
  }
}

absl::StatusOr<std::vector<StoredExecutionEvent>> ExecutionStore::Events(const std::string& id) const {
  std::lock_guard lock(mutex_);
  try {
    std::vector<StoredExecutionEvent> events;
    SQLite::Statement query(*database_,
                            "SELECT time_s, kind, task_id, worker_id, detail FROM execution_events WHERE execution_id = ? "
                            "ORDER BY event_index");
    query.bind(1, id);
    while (query.executeStep()) {
      events.push_back({query.getColumn(0).getDouble(), query.getColumn(1).getString(), query.getColumn(2).getString(),
                        query.getColumn(3).getString(), query.getColumn(4).getString()});
    }
    return events;
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot read an execution's history", e);
  }
}

absl::Status ExecutionStore::RecordTaskDuration(const std::string& worker_id, const std::string& task_id,
                                                double duration_s, const std::string& execution_id) {
  if (!std::isfinite(duration_s) || duration_s < 0.0) {
    return absl::InvalidArgumentError(StrCat("duration_s: ", duration_s, " is not a duration"));
  }
  std::lock_guard lock(mutex_);
  try {
    SQLite::Statement insert(*database_,
                             "INSERT INTO task_durations (worker_id, task_id, duration_s, execution_id) VALUES (?, ?, ?, ?)");
    insert.bind(1, worker_id);
    insert.bind(2, task_id);
    insert.bind(3, duration_s);
    insert.bind(4, execution_id);
    insert.exec();
    return absl::OkStatus();
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot store a task duration", e);
  }
}

absl::StatusOr<std::map<std::pair<std::string, std::string>, std::vector<double>>> ExecutionStore::TaskDurations(int per_task) const {
  std::lock_guard lock(mutex_);
  try {
    std::map<std::pair<std::string, std::string>, std::vector<double>> durations;
    SQLite::Statement query(*database_, "SELECT worker_id, task_id, duration_s FROM task_durations ORDER BY seq DESC");
    while (query.executeStep()) {
      auto& samples = durations[{query.getColumn(0).getString(), query.getColumn(1).getString()}];
      if (static_cast<int>(samples.size()) < per_task) samples.push_back(query.getColumn(2).getDouble());
    }
    for (auto& [key, samples] : durations) std::reverse(samples.begin(), samples.end());
    return durations;
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot read task durations", e);
  }
}

absl::Status ExecutionStore::PutDurationEstimate(const std::string& digest, const std::string& estimate, int keep) {
  std::lock_guard lock(mutex_);
  try {
    SQLite::Transaction transaction(*database_);
    SQLite::Statement insert(*database_, "INSERT OR REPLACE INTO duration_estimates (digest, estimate) VALUES (?, ?)");
    insert.bind(1, digest);
    insert.bind(2, estimate);
    insert.exec();
    SQLite::Statement prune(*database_,
                            "DELETE FROM duration_estimates WHERE seq NOT IN "
                            "(SELECT seq FROM duration_estimates ORDER BY seq DESC LIMIT ?)");
    prune.bind(1, keep);
    prune.exec();
    transaction.commit();
    return absl::OkStatus();
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot store a duration estimate", e);
  }
}

absl::StatusOr<std::optional<std::string>> ExecutionStore::GetDurationEstimate(const std::string& digest) const {
  std::lock_guard lock(mutex_);
  try {
    SQLite::Statement query(*database_, "SELECT estimate FROM duration_estimates WHERE digest = ?");
    query.bind(1, digest);
    if (!query.executeStep()) return std::optional<std::string>();
    return std::optional<std::string>(query.getColumn(0).getString());
  } catch (const SQLite::Exception& e) {
    return Unavailable("cannot read a duration estimate", e);
  }
}

}  // namespace tandem::db
