#include "db/migrations.h"

#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

#include "SQLiteCpp/Exception.h"
#include "SQLiteCpp/Statement.h"
#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::db {
namespace {

// Migration N (1-based) takes user_version N-1 to N. Append only: never edit a migration that shipped.
// Poses are stored as columns (px..pz position, qx..qw quaternion); kinds and states as readable text.
// A list of SQL, not steps of logic: it grows with every schema change, so it is exempt from the size check.
const std::vector<std::string_view>& Migrations() {  // NOLINT(readability-function-size)
  static const std::vector<std::string_view> migrations = {
      R"sql(
CREATE TABLE cell (
  id INTEGER PRIMARY KEY CHECK (id = 1),
  scene_name TEXT NOT NULL DEFAULT '',
  version INTEGER NOT NULL DEFAULT 0,
  base_px REAL NOT NULL DEFAULT 0, base_py REAL NOT NULL DEFAULT 0, base_pz REAL NOT NULL DEFAULT 0,
  base_qx REAL NOT NULL DEFAULT 0, base_qy REAL NOT NULL DEFAULT 0, base_qz REAL NOT NULL DEFAULT 0,
  base_qw REAL NOT NULL DEFAULT 1,
  human_px REAL NOT NULL DEFAULT 0, human_py REAL NOT NULL DEFAULT 0, human_pz REAL NOT NULL DEFAULT 0,
  human_qx REAL NOT NULL DEFAULT 0, human_qy REAL NOT NULL DEFAULT 0, human_qz REAL NOT NULL DEFAULT 0,
  human_qw REAL NOT NULL DEFAULT 1
);
INSERT INTO cell (id) VALUES (1);

CREATE TABLE robot_joints (
  joint_index INTEGER PRIMARY KEY,
  joint_name TEXT NOT NULL UNIQUE,
  position REAL NOT NULL
);

CREATE TABLE obstacles (
  id TEXT PRIMARY KEY,
  shape TEXT NOT NULL CHECK (shape IN ('box', 'cylinder', 'sphere')),
  sx REAL, sy REAL, sz REAL,
  radius REAL, length REAL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL
);

CREATE TABLE slots (
  label TEXT PRIMARY KEY,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL
);

CREATE TABLE slot_required_tags (
  slot_label TEXT NOT NULL REFERENCES slots(label) ON DELETE CASCADE,
  key TEXT NOT NULL,
  value TEXT NOT NULL,
  PRIMARY KEY (slot_label, key)
);

CREATE TABLE objects (
  id TEXT PRIMARY KEY,
  kind TEXT NOT NULL CHECK (kind IN ('cube')),
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL, qw REAL NOT NULL,
  sx REAL NOT NULL, sy REAL NOT NULL, sz REAL NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('free', 'grasped', 'placed')),
  slot_label TEXT REFERENCES slots(label),
  CHECK ((state = 'placed') = (slot_label IS NOT NULL))
);
-- A slot holds at most one object; filled_by is derived from this column, so the two cannot disagree.
CREATE UNIQUE INDEX objects_one_per_slot ON objects(slot_label) WHERE slot_label IS NOT NULL;

CREATE TABLE object_tags (
  object_id TEXT NOT NULL REFERENCES objects(id) ON DELETE CASCADE,
  key TEXT NOT NULL,
  value TEXT NOT NULL,
  PRIMARY KEY (object_id, key)
);
CREATE INDEX object_tags_by_value ON object_tags(key, value);
)sql",
      // 2: executions and their histories. The snapshot is the server's serialization of the execution
      // (the API's JSON mapping), kept opaque here; state is a column so that a restart can find the
      // executions it interrupted.
      R"sql(
CREATE TABLE executions (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT NOT NULL UNIQUE,
  state TEXT NOT NULL CHECK (state IN ('running', 'succeeded', 'failed', 'cancelled', 'interrupted')),
  snapshot TEXT NOT NULL
);

CREATE TABLE execution_events (
  execution_id TEXT NOT NULL REFERENCES executions(id) ON DELETE CASCADE,
  event_index INTEGER NOT NULL,
  time_s REAL NOT NULL,
  kind TEXT NOT NULL,
  task_id TEXT NOT NULL,
  worker_id TEXT NOT NULL,
  detail TEXT NOT NULL,
  PRIMARY KEY (execution_id, event_index)
);
)sql",
      // 3: what finished tasks took, per worker and task, for plans that learn durations from execution.
      R"sql(
CREATE TABLE task_durations (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  worker_id TEXT NOT NULL,
  task_id TEXT NOT NULL,
  duration_s REAL NOT NULL CHECK (duration_s >= 0),
  execution_id TEXT NOT NULL
);
CREATE INDEX task_durations_by_task ON task_durations(worker_id, task_id);
)sql",
      // 4: whether the cell is guarded (nobody inside while the robot moves).
      R"sql(
ALTER TABLE cell ADD COLUMN guarded INTEGER NOT NULL DEFAULT 0 CHECK (guarded IN (0, 1));
)sql",
      // 5: the cell's speed-and-separation monitoring; a cell stored before it gets the defaults of
      // model::SeparationMonitoring. The CHECKs restate model::ValidateSeparationMonitoring's ranges.
      R"sql(
ALTER TABLE cell ADD COLUMN protective_distance_m REAL NOT NULL DEFAULT 0.05
  CHECK (protective_distance_m >= 0);
ALTER TABLE cell ADD COLUMN slowdown_distance_m REAL NOT NULL DEFAULT 0.30
  CHECK (slowdown_distance_m > protective_distance_m AND slowdown_distance_m <= 5);
ALTER TABLE cell ADD COLUMN reduced_speed_fraction REAL NOT NULL DEFAULT 0.1
  CHECK (reduced_speed_fraction > 0 AND reduced_speed_fraction <= 1);
)sql",
      // 6: the robot's durations estimated by planning, per digest of the scene content they hold for;
      // the estimate is the server's serialization (the API's JSON mapping of DurationEstimate), opaque here.
      R"sql(
CREATE TABLE duration_estimates (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  digest TEXT NOT NULL UNIQUE,
  estimate TEXT NOT NULL
);
)sql",
      // 7: the readiness probe's row, rewritten at every probe (a write that reaches the disk).
      R"sql(
CREATE TABLE readiness_probe (
  id INTEGER PRIMARY KEY CHECK (id = 1),
  probed_at REAL NOT NULL,
  payload BLOB NOT NULL
);
)sql",
      // 8: the request that started an execution (the server's serialization, opaque here), so that an
      // interrupted one can be resumed; empty for executions stored before.
      R"sql(
ALTER TABLE executions ADD COLUMN request TEXT NOT NULL DEFAULT '';
)sql",
  };
  return migrations;
}

}  // namespace

int LatestSchemaVersion() { return static_cast<int>(Migrations().size()); }

absl::Status CheckIsTandemDatabase(SQLite::Database& database) {
  try {
    const int application_id = database.execAndGet("PRAGMA application_id").getInt();
    const int version = database.execAndGet("PRAGMA user_version").getInt();
    SQLite::Statement tables(database, "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name");
    std::vector<std::string> names;
    while (tables.executeStep()) names.push_back(tables.getColumn(0).getString());
    const bool empty = names.empty() && version == 0 && application_id == 0;
    const bool has_cell = std::find(names.begin(), names.end(), "cell") != names.end();
    const bool ours = application_id == kApplicationId || (application_id == 0 && version > 0 && has_cell);
    if (!empty && !ours) {
      std::string listed;
      for (std::size_t i = 0; i < names.size() && i < 5; ++i) listed += StrCat(i == 0 ? "" : ", ", Quoted(names[i]));
      if (names.size() > 5) listed += StrCat(", ... (", names.size(), " tables)");
      return absl::FailedPreconditionError(
          StrCat("not a Tandem scene database (application_id ", application_id, ", user_version ", version,
                 names.empty() ? std::string(", no tables") : StrCat(", tables ", listed),
                 "); it was left unchanged: give --db a Tandem database or a new file"));
    }
    if (version > LatestSchemaVersion()) {
      return absl::FailedPreconditionError(
          StrCat("database schema version ", version, " is newer than this build's ", LatestSchemaVersion(),
                 "; it was left unchanged: upgrade tandem-server or use another --db file"));
    }
  } catch (const SQLite::Exception& e) {
    return absl::FailedPreconditionError(
        StrCat("not a readable SQLite database (", e.what(), "); it was left unchanged"));
  }
  return absl::OkStatus();
}

absl::Status Migrate(SQLite::Database& database) {
  try {
    const int current = database.execAndGet("PRAGMA user_version").getInt();
    if (current > LatestSchemaVersion()) {
      return absl::FailedPreconditionError(
          StrCat("database schema version ", current, " is newer than this build's ", LatestSchemaVersion(),
                       "; upgrade tandem-server or use another --db file"));
    }
    for (int version = current; version < LatestSchemaVersion(); ++version) {
      database.exec("BEGIN IMMEDIATE");
      try {
        database.exec(std::string(Migrations()[static_cast<size_t>(version)]));
        // PRAGMA takes no bound parameters; the value is our own integer.
        database.exec(StrCat("PRAGMA user_version = ", version + 1));
        database.exec("COMMIT");
      } catch (...) {
        database.exec("ROLLBACK");
        throw;
      }
    }
    if (database.execAndGet("PRAGMA application_id").getInt() != kApplicationId) {
      database.exec(StrCat("PRAGMA application_id = ", kApplicationId));  // our own integer, as above
    }
  } catch (const SQLite::Exception& e) {
    return absl::InternalError(StrCat("schema migration failed: ", e.what()));
  }
  return absl::OkStatus();
}

}  // namespace tandem::db
