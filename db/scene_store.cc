#include "db/scene_store.h"

#include <sys/statvfs.h>

#include <filesystem>
#include <utility>

#include <sqlite3.h>

#include "SQLiteCpp/Backup.h"
#include "SQLiteCpp/Exception.h"
#include "SQLiteCpp/Statement.h"
#include "core/common/quote.h"
#include "core/common/str_cat.h"
#include "core/model/scene_validation.h"
#include "db/migrations.h"

namespace tandem::db {
namespace {

using model::HumanState;
using model::Object;
using model::Pose;
using model::RobotConfiguration;
using model::Scene;
using model::Slot;
using model::Tags;

constexpr int kBusyTimeoutMs = 5000;
// The readiness probe waits less for a lock than a write does: a lock held longer than this is a server
// that cannot write, to report within a probe interval.
constexpr int kProbeBusyTimeoutMs = 500;
// What the probe writes each time: enough to need new pages, so that a full volume fails it.
constexpr int kProbeBytes = 4096;

// SQLite's failures as the caller can act on them: a storage fault (busy, read-only, full, I/O) is
// UNAVAILABLE, to retry once the operator fixed the storage; a damaged file is FAILED_PRECONDITION.
absl::Status FromSqliteError(const SQLite::Exception& e) {
  switch (e.getErrorCode() & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return absl::UnavailableError(StrCat("scene database is busy, try again: ", e.what()));
    case SQLITE_READONLY:
    case SQLITE_FULL:
    case SQLITE_IOERR:
    case SQLITE_CANTOPEN:
      return absl::UnavailableError(StrCat("scene database cannot be written (storage fault): ", e.what()));
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return absl::FailedPreconditionError(StrCat("scene database file is damaged: ", e.what()));
    default:
      return absl::InternalError(StrCat("scene database error: ", e.what()));
  }
}

// Binds a pose to 7 consecutive parameters starting at `first`; returns the next free index.
int BindPose(SQLite::Statement& statement, int first, const Pose& pose) {
  statement.bind(first, pose.position.x);
  statement.bind(first + 1, pose.position.y);
  statement.bind(first + 2, pose.position.z);
  statement.bind(first + 3, pose.orientation.x);
  statement.bind(first + 4, pose.orientation.y);
  statement.bind(first + 5, pose.orientation.z);
  statement.bind(first + 6, pose.orientation.w);
  return first + 7;
}

Pose ReadPose(SQLite::Statement& row, int first) {
  Pose pose;
  pose.position = {row.getColumn(first).getDouble(), row.getColumn(first + 1).getDouble(),
                   row.getColumn(first + 2).getDouble()};
  pose.orientation = {row.getColumn(first + 3).getDouble(), row.getColumn(first + 4).getDouble(),
                      row.getColumn(first + 5).getDouble(), row.getColumn(first + 6).getDouble()};
  return pose;
}

void InsertTags(SQLite::Database& db, const char* table, const char* owner_column, const std::string& owner,
                const Tags& tags) {
  SQLite::Statement insert(db, StrCat("INSERT INTO ", table, " (", owner_column, ", key, value) VALUES (?, ?, ?)"));
  for (const auto& [key, value] : tags) {
    insert.bind(1, owner);
    insert.bind(2, key);
    insert.bind(3, value);
    insert.exec();
    insert.reset();
  }
}

Tags ReadTags(SQLite::Database& db, const char* table, const char* owner_column, const std::string& owner) {
  SQLite::Statement select(db, StrCat("SELECT key, value FROM ", table, " WHERE ", owner_column, " = ?"));
  select.bind(1, owner);
  Tags tags;
  while (select.executeStep()) tags.emplace(select.getColumn(0).getString(), select.getColumn(1).getString());
  return tags;
}

// --- objects -------------------------------------------------------------------------------------------

constexpr const char* kObjectColumns = "id, kind, px, py, pz, qx, qy, qz, qw, sx, sy, sz, state, slot_label";

Object ReadObjectRow(SQLite::Database& db, SQLite::Statement& row) {
  Object object;
  object.id = row.getColumn(0).getString();
  // The CHECK constraints of the schema guarantee known names.
  object.kind = model::ParseObjectKind(row.getColumn(1).getString()).value_or(model::ObjectKind::kUnspecified);
  object.pose = ReadPose(row, 2);
  object.size = {row.getColumn(9).getDouble(), row.getColumn(10).getDouble(), row.getColumn(11).getDouble()};
  object.state = model::ParseObjectState(row.getColumn(12).getString()).value_or(model::ObjectState::kUnspecified);
  if (!row.getColumn(13).isNull()) object.slot_label = row.getColumn(13).getString();
  object.tags = ReadTags(db, "object_tags", "object_id", object.id);
  return object;
}

std::optional<Object> FindObject(SQLite::Database& db, const std::string& id) {
  SQLite::Statement select(db, StrCat("SELECT ", kObjectColumns, " FROM objects WHERE id = ?"));
  select.bind(1, id);
  if (!select.executeStep()) return std::nullopt;
  return ReadObjectRow(db, select);
}

void InsertObject(SQLite::Database& db, const Object& object) {
  SQLite::Statement insert(db, StrCat("INSERT INTO objects (", kObjectColumns,
                                            ") VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"));
  insert.bind(1, object.id);
  insert.bind(2, std::string(model::ToString(object.kind)));
  int next = BindPose(insert, 3, object.pose);
  insert.bind(next, object.size.x);
  insert.bind(next + 1, object.size.y);
  insert.bind(next + 2, object.size.z);
  insert.bind(next + 3, std::string(model::ToString(object.state)));
  if (object.slot_label.empty()) {
    insert.bind(next + 4);
  } else {
    insert.bind(next + 4, object.slot_label);
  }
  insert.exec();
  InsertTags(db, "object_tags", "object_id", object.id, object.tags);
}

void DeleteObjectRows(SQLite::Database& db, const std::string& id) {
  SQLite::Statement remove(db, "DELETE FROM objects WHERE id = ?");  // tags cascade
  remove.bind(1, id);
  remove.exec();
}

// An object's slot must exist and be free (or already hold this very object).
absl::Status CheckSlotAvailable(SQLite::Database& db, const Object& object, std::string_view field) {
  if (object.slot_label.empty()) return absl::OkStatus();
  SQLite::Statement slot(db, "SELECT (SELECT id FROM objects WHERE slot_label = slots.label) FROM slots WHERE label = ?");
  slot.bind(1, object.slot_label);
  if (!slot.executeStep()) {
    return absl::InvalidArgumentError(
        StrCat(field, ".slot_label: ", Quoted(object.slot_label), " names no slot of the scene"));
  }
  if (!slot.getColumn(0).isNull() && slot.getColumn(0).getString() != object.id) {
    return absl::FailedPreconditionError(StrCat(field, ".slot_label: slot \"", object.slot_label,
                                                      "\" is already filled by \"", slot.getColumn(0).getString(),
                                                      "\""));
  }
  return absl::OkStatus();
}

// --- slots ---------------------------------------------------------------------------------------------

constexpr const char* kSlotColumns =
    "label, px, py, pz, qx, qy, qz, qw, (SELECT id FROM objects WHERE objects.slot_label = slots.label)";

Slot ReadSlotRow(SQLite::Database& db, SQLite::Statement& row) {
  Slot slot;
  slot.label = row.getColumn(0).getString();
  slot.pose = ReadPose(row, 1);
  if (!row.getColumn(8).isNull()) slot.filled_by = row.getColumn(8).getString();
  slot.required_tags = ReadTags(db, "slot_required_tags", "slot_label", slot.label);
  return slot;
}

std::optional<Slot> FindSlot(SQLite::Database& db, const std::string& label) {
  SQLite::Statement select(db, StrCat("SELECT ", kSlotColumns, " FROM slots WHERE label = ?"));
  select.bind(1, label);
  if (!select.executeStep()) return std::nullopt;
  return ReadSlotRow(db, select);
}

void InsertSlot(SQLite::Database& db, const Slot& slot) {
  SQLite::Statement insert(db, "INSERT INTO slots (label, px, py, pz, qx, qy, qz, qw) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
  insert.bind(1, slot.label);
  BindPose(insert, 2, slot.pose);
  insert.exec();
  InsertTags(db, "slot_required_tags", "slot_label", slot.label, slot.required_tags);
}

// --- obstacles, robot, human ---------------------------------------------------------------------------

void InsertObstacle(SQLite::Database& db, const model::Obstacle& obstacle) {
  SQLite::Statement insert(db,
                           "INSERT INTO obstacles (id, shape, sx, sy, sz, radius, length, px, py, pz, qx, qy, qz, qw) "
                           "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  insert.bind(1, obstacle.id);
  for (int column = 3; column <= 7; ++column) insert.bind(column);  // NULL unless the shape uses it
  if (const auto* box = std::get_if<model::Box>(&obstacle.shape)) {
    insert.bind(2, "box");
    insert.bind(3, box->size.x);
    insert.bind(4, box->size.y);
    insert.bind(5, box->size.z);
  } else if (const auto* cylinder = std::get_if<model::Cylinder>(&obstacle.shape)) {
    insert.bind(2, "cylinder");
    insert.bind(6, cylinder->radius);
    insert.bind(7, cylinder->length);
  } else {
    insert.bind(2, "sphere");
    insert.bind(6, std::get<model::Sphere>(obstacle.shape).radius);
  }
  BindPose(insert, 8, obstacle.pose);
  insert.exec();
}

std::vector<model::Obstacle> ReadObstacles(SQLite::Database& db) {
  SQLite::Statement select(db,
                           "SELECT id, shape, sx, sy, sz, radius, length, px, py, pz, qx, qy, qz, qw "
                           "FROM obstacles ORDER BY id");
  std::vector<model::Obstacle> obstacles;
  while (select.executeStep()) {
    model::Obstacle obstacle;
    obstacle.id = select.getColumn(0).getString();
    const std::string shape = select.getColumn(1).getString();
    if (shape == "box") {
      obstacle.shape = model::Box{{select.getColumn(2).getDouble(), select.getColumn(3).getDouble(),
                                   select.getColumn(4).getDouble()}};
    } else if (shape == "cylinder") {
      obstacle.shape = model::Cylinder{select.getColumn(5).getDouble(), select.getColumn(6).getDouble()};
    } else {
      obstacle.shape = model::Sphere{select.getColumn(5).getDouble()};
    }
    obstacle.pose = ReadPose(select, 7);
    obstacles.push_back(std::move(obstacle));
  }
  return obstacles;
}

void WriteRobot(SQLite::Database& db, const RobotConfiguration& robot) {
  db.exec("DELETE FROM robot_joints");
  SQLite::Statement insert(db, "INSERT INTO robot_joints (joint_index, joint_name, position) VALUES (?, ?, ?)");
  for (size_t i = 0; i < robot.joint_names.size(); ++i) {
    insert.bind(1, static_cast<int64_t>(i));
    insert.bind(2, robot.joint_names[i]);
    insert.bind(3, robot.positions[i]);
    insert.exec();
    insert.reset();
  }
}

RobotConfiguration ReadRobot(SQLite::Database& db) {
  SQLite::Statement select(db, "SELECT joint_name, position FROM robot_joints ORDER BY joint_index");
  RobotConfiguration robot;
  while (select.executeStep()) {
    robot.joint_names.push_back(select.getColumn(0).getString());
    robot.positions.push_back(select.getColumn(1).getDouble());
  }
  return robot;
}

void WriteHuman(SQLite::Database& db, const HumanState& human) {
  SQLite::Statement update(db,
                           "UPDATE cell SET human_px = ?, human_py = ?, human_pz = ?, human_qx = ?, human_qy = ?, "
                           "human_qz = ?, human_qw = ? WHERE id = 1");
  BindPose(update, 1, human.pose);
  update.exec();
}

// Appends "AND EXISTS(...)" per required tag; the tag values are bound later, in map order.
std::string TagFilterSql(const Tags& tags, const char* table, const char* owner_column, const char* owner_key) {
  std::string sql;
  for (size_t i = 0; i < tags.size(); ++i) {
    sql += StrCat(" AND EXISTS (SELECT 1 FROM ", table, " t WHERE t.", owner_column, " = ", owner_key,
                    " AND t.key = ? AND t.value = ?)");
  }
  return sql;
}

int BindTags(SQLite::Statement& statement, int first, const Tags& tags) {
  for (const auto& [key, value] : tags) {
    statement.bind(first++, key);
    statement.bind(first++, value);
  }
  return first;
}

// Rolls back the open transaction, if SQLite has not already rolled it back by itself.
void RollbackIfOpen(SQLite::Database& db) {
  if (sqlite3_get_autocommit(db.getHandle()) == 0) db.exec("ROLLBACK");
}

// The rows of `select` (bound with `limit` + 1 as its LIMIT: one extra row tells whether another page
// follows) as a page of at most `limit` items.
template <typename T, typename ReadRow>
Page<T> ReadPage(SQLite::Statement& select, int limit, ReadRow&& read_row) {
  Page<T> page;
  while (select.executeStep()) page.items.push_back(read_row(select));
  if (page.items.size() > static_cast<size_t>(limit)) {
    page.items.pop_back();
    page.more = true;
  }
  return page;
}

absl::Status NotFound(std::string_view what, const std::string& key) {
  return absl::NotFoundError(StrCat(what, " ", Quoted(key), " not found"));
}

// The item `find` returns for `key`, or NOT_FOUND naming `what`.
template <typename T, typename Find>
absl::StatusOr<T> FoundOrNotFound(Find&& find, std::string_view what, const std::string& key) {
  if (std::optional<T> item = find(key)) return *std::move(item);
  return NotFound(what, key);
}

}  // namespace

SceneStore::SceneStore(std::unique_ptr<SQLite::Database> database, std::unique_ptr<SQLite::Database> reader,
                       std::unique_ptr<SQLite::Database> prober)
    : database_(std::move(database)), reader_(std::move(reader)), prober_(std::move(prober)) {}

absl::StatusOr<std::unique_ptr<SceneStore>> SceneStore::Open(const std::string& path) {
  try {
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    std::error_code ignored;
    if (!parent.empty()) std::filesystem::create_directories(parent, ignored);
    // SQLite says only "unable to open database file" on a read-only volume (its WAL needs files beside
    // the database): the cause is named instead.
    struct statvfs volume {};
    if (::statvfs(parent.empty() ? "." : parent.c_str(), &volume) == 0 && (volume.f_flag & ST_RDONLY) != 0) {
      return absl::FailedPreconditionError(StrCat("--db ", path, ": its volume is read-only (", parent.string(),
                                                  "); the server writes its scene database there: mount it "
                                                  "read-write, or give --db a file on a writable volume"));
    }
    auto database =
        std::make_unique<SQLite::Database>(path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE | SQLite::OPEN_FULLMUTEX);
    database->setBusyTimeout(kBusyTimeoutMs);
    // Before anything is written: another program's file or a newer schema stays exactly as it was.
    if (auto status = CheckIsTandemDatabase(*database); !status.ok()) {
      return absl::Status(status.code(), StrCat("--db ", path, ": ", status.message()));
    }
    database->exec("PRAGMA journal_mode = WAL");
    database->exec("PRAGMA foreign_keys = ON");
    // FULL: a committed import survives power loss too, not only a crashed process; writes are rare.
    database->exec("PRAGMA synchronous = FULL");
    if (auto status = Migrate(*database); !status.ok()) return status;
    // Reads and the readiness probe have connections of their own: in WAL mode a read needs no lock, and
    // neither waits behind a write that waits out another process's lock.
    auto reader = std::make_unique<SQLite::Database>(path, SQLite::OPEN_READWRITE | SQLite::OPEN_FULLMUTEX);
    reader->setBusyTimeout(kBusyTimeoutMs);
    auto prober = std::make_unique<SQLite::Database>(path, SQLite::OPEN_READWRITE | SQLite::OPEN_FULLMUTEX);
    prober->setBusyTimeout(kProbeBusyTimeoutMs);
    prober->exec("PRAGMA synchronous = FULL");
    return std::unique_ptr<SceneStore>(new SceneStore(std::move(database), std::move(reader), std::move(prober)));
  } catch (const SQLite::Exception& e) {
    return absl::UnavailableError(StrCat("cannot open scene database ", Quoted(path), ": ", e.what()));
  }
}

absl::StatusOr<std::int64_t> SceneStore::Write(const std::function<absl::Status()>& body) {
  std::lock_guard lock(mutex_);
  SQLite::Database& db = *database_;
  try {
    db.exec("BEGIN IMMEDIATE");
    try {
      if (absl::Status status = body(); !status.ok()) {
        RollbackIfOpen(db);
        return status;
      }
      db.exec("UPDATE cell SET version = version + 1 WHERE id = 1");
      const std::int64_t version = db.execAndGet("SELECT version FROM cell WHERE id = 1").getInt64();
      db.exec("COMMIT");
      return version;
    } catch (...) {
      RollbackIfOpen(db);
      throw;
    }
  } catch (const SQLite::Exception& e) {
    return FromSqliteError(e);
  }
}

absl::Status SceneStore::CheckWritable() {
  std::lock_guard lock(probe_mutex_);
  SQLite::Database& db = *prober_;
  try {
    db.exec("BEGIN IMMEDIATE");
    try {
      // A real write, committed and synced: a rolled-back one never meets a full or read-only volume.
      db.exec(StrCat("INSERT OR REPLACE INTO readiness_probe (id, probed_at, payload) "
                     "VALUES (1, julianday('now'), randomblob(", kProbeBytes, "))"));
      db.exec("COMMIT");
      return absl::OkStatus();
    } catch (...) {
      RollbackIfOpen(db);
      throw;
    }
  } catch (const SQLite::Exception& e) {
    return FromSqliteError(e);
  }
}

absl::StatusOr<std::int64_t> SceneStore::Version() const {
  std::lock_guard lock(read_mutex_);
  try {
    return database_->execAndGet("SELECT version FROM cell WHERE id = 1").getInt64();
  } catch (const SQLite::Exception& e) {
    return FromSqliteError(e);
  }
}

absl::StatusOr<std::int64_t> SceneStore::Backup(const std::string& destination) {
  std::lock_guard lock(mutex_);
  try {
    SQLite::Database copy(destination, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    SQLite::Backup backup(copy, *database_);
    backup.executeStep();  // every page at once: one read transaction, so one consistent state
    copy.exec("PRAGMA journal_mode = DELETE");
    return copy.execAndGet("SELECT version FROM cell WHERE id = 1").getInt64();
  } catch (const SQLite::Exception& e) {
    return absl::UnavailableError(StrCat("cannot back up the database to ", destination, ": ", e.what()));
  }
}

absl::StatusOr<std::int64_t> SceneStore::ImportScene(const Scene& scene) {
  if (auto status = model::ValidateScene(scene); !status.ok()) return status;
  return Write([&]() -> absl::Status {
    SQLite::Database& db = *database_;
    // Children first, so foreign keys hold at every statement.
    db.exec("DELETE FROM object_tags; DELETE FROM objects; DELETE FROM slot_required_tags; DELETE FROM slots; "
            "DELETE FROM obstacles;");
    SQLite::Statement cell(db,
                           "UPDATE cell SET scene_name = ?, base_px = ?, base_py = ?, base_pz = ?, base_qx = ?, "
                           "base_qy = ?, base_qz = ?, base_qw = ?, guarded = ?, protective_distance_m = ?, "
                           "slowdown_distance_m = ?, reduced_speed_fraction = ? WHERE id = 1");
    cell.bind(1, scene.name);
    const int next = BindPose(cell, 2, scene.robot_base);
    cell.bind(next, scene.guarded ? 1 : 0);
    cell.bind(next + 1, scene.separation_monitoring.protective_distance_m);
    cell.bind(next + 2, scene.separation_monitoring.slowdown_distance_m);
    cell.bind(next + 3, scene.separation_monitoring.reduced_speed_fraction);
    cell.exec();
    WriteHuman(db, scene.human);
    WriteRobot(db, scene.robot);
    for (const auto& obstacle : scene.obstacles) InsertObstacle(db, obstacle);
    for (const auto& slot : scene.slots) InsertSlot(db, slot);
    for (const auto& object : scene.objects) InsertObject(db, object);
    return absl::OkStatus();
  });
}

absl::StatusOr<Scene> SceneStore::GetScene() const {
  std::lock_guard lock(read_mutex_);
  SQLite::Database& db = *reader_;
  try {
    // One read transaction: a consistent snapshot even while another process writes.
    db.exec("BEGIN");
    const std::int64_t version = db.execAndGet("SELECT version FROM cell WHERE id = 1").getInt64();
    if (snapshot_ && snapshot_->version == version) {
      db.exec("COMMIT");
      return *snapshot_;
    }
    Scene scene;
    {
      SQLite::Statement cell(db,
                             "SELECT scene_name, version, base_px, base_py, base_pz, base_qx, base_qy, base_qz, "
                             "base_qw, human_px, human_py, human_pz, human_qx, human_qy, human_qz, human_qw, guarded, "
                             "protective_distance_m, slowdown_distance_m, reduced_speed_fraction "
                             "FROM cell WHERE id = 1");
      cell.executeStep();
      scene.name = cell.getColumn(0).getString();
      scene.version = cell.getColumn(1).getInt64();
      scene.robot_base = ReadPose(cell, 2);
      scene.human.pose = ReadPose(cell, 9);
      scene.guarded = cell.getColumn(16).getInt() != 0;
      scene.separation_monitoring = {cell.getColumn(17).getDouble(), cell.getColumn(18).getDouble(),
                                     cell.getColumn(19).getDouble()};
    }
    scene.robot = ReadRobot(db);
    scene.obstacles = ReadObstacles(db);
    {
      SQLite::Statement slots(db, StrCat("SELECT ", kSlotColumns, " FROM slots ORDER BY label"));
      while (slots.executeStep()) scene.slots.push_back(ReadSlotRow(db, slots));
    }
    {
      SQLite::Statement objects(db, StrCat("SELECT ", kObjectColumns, " FROM objects ORDER BY id"));
      while (objects.executeStep()) scene.objects.push_back(ReadObjectRow(db, objects));
    }
    db.exec("COMMIT");
    snapshot_ = scene;
    return scene;
  } catch (const SQLite::Exception& e) {
    RollbackIfOpen(db);
    return FromSqliteError(e);
  }
}

absl::StatusOr<Page<Object>> SceneStore::ListObjects(const ObjectQuery& query) const {
  std::lock_guard lock(read_mutex_);
  SQLite::Database& db = *reader_;
  try {
    std::string sql = StrCat("SELECT ", kObjectColumns, " FROM objects WHERE id > ?");
    if (query.state != model::ObjectState::kUnspecified) sql += " AND state = ?";
    sql += StrCat(TagFilterSql(query.tags, "object_tags", "object_id", "objects.id"), " ORDER BY id LIMIT ?");
    SQLite::Statement select(db, sql);
    int next = 1;
    select.bind(next++, query.after_id);
    if (query.state != model::ObjectState::kUnspecified) select.bind(next++, std::string(model::ToString(query.state)));
    next = BindTags(select, next, query.tags);
    select.bind(next, query.limit + 1);
    return ReadPage<Object>(select, query.limit, [&](SQLite::Statement& row) { return ReadObjectRow(db, row); });
  } catch (const SQLite::Exception& e) {
    return FromSqliteError(e);
  }
}

absl::StatusOr<Object> SceneStore::GetObject(const std::string& id) const {
  std::lock_guard lock(read_mutex_);
  try {
    return FoundOrNotFound<Object>([&](const std::string& key) { return FindObject(*reader_, key); }, "object", id);
  } catch (const SQLite::Exception& e) {
    return FromSqliteError(e);
  }
}

absl::StatusOr<std::int64_t> SceneStore::CreateObject(const Object& object) {
  if (auto status = model::ValidateObject(object, "object"); !status.ok()) return status;
  return Write([&]() -> absl::Status {
    if (FindObject(*database_, object.id)) {
      return absl::AlreadyExistsError(StrCat("object.id: an object ", Quoted(object.id), " already exists"));
    }
    if (auto status = CheckSlotAvailable(*database_, object, "object"); !status.ok()) return status;
    InsertObject(*database_, object);
    return absl::OkStatus();
  });
}

absl::StatusOr<std::pair<Object, std::int64_t>> SceneStore::UpdateObject(
    const std::string& id, const std::function<absl::Status(Object&)>& mutate) {
  Object updated;
  auto version = Write([&]() -> absl::Status {
    auto current = FindObject(*database_, id);
    if (!current) return NotFound("object", id);
    updated = *std::move(current);
    if (auto status = mutate(updated); !status.ok()) return status;
    if (updated.id != id) {
      return absl::InvalidArgumentError(StrCat("object.id: cannot change ", Quoted(id), " to ", Quoted(updated.id)));
    }
    if (auto status = model::ValidateObject(updated, "object"); !status.ok()) return status;
    if (auto status = CheckSlotAvailable(*database_, updated, "object"); !status.ok()) return status;
    DeleteObjectRows(*database_, id);
    InsertObject(*database_, updated);
    return absl::OkStatus();
  });
  if (!version.ok()) return version.status();
  return std::pair{std::move(updated), *version};
}

absl::StatusOr<std::int64_t> SceneStore::DeleteObject(const std::string& id) {
  return Write([&]() -> absl::Status {
    if (!FindObject(*database_, id)) return NotFound("object", id);
    DeleteObjectRows(*database_, id);
    return absl::OkStatus();
  });
}

absl::StatusOr<Page<Slot>> SceneStore::ListSlots(const SlotQuery& query) const {
  std::lock_guard lock(read_mutex_);
  SQLite::Database& db = *reader_;
  try {
    const std::string sql =
        StrCat("SELECT ", kSlotColumns, " FROM slots WHERE label > ?",
                     TagFilterSql(query.required_tags, "slot_required_tags", "slot_label", "slots.label"),
                     " ORDER BY label LIMIT ?");
    SQLite::Statement select(db, sql);
    select.bind(1, query.after_label);
    const int next = BindTags(select, 2, query.required_tags);
    select.bind(next, query.limit + 1);
    return ReadPage<Slot>(select, query.limit, [&](SQLite::Statement& row) { return ReadSlotRow(db, row); });
  } catch (const SQLite::Exception& e) {
    return FromSqliteError(e);
  }
}

absl::StatusOr<Slot> SceneStore::GetSlot(const std::string& label) const {
  std::lock_guard lock(read_mutex_);
  try {
    return FoundOrNotFound<Slot>([&](const std::string& key) { return FindSlot(*reader_, key); }, "slot", label);
  } catch (const SQLite::Exception& e) {
    return FromSqliteError(e);
  }
}

absl::StatusOr<std::int64_t> SceneStore::CreateSlot(const Slot& slot) {
  if (auto status = model::ValidateSlot(slot, "slot"); !status.ok()) return status;
  if (!slot.filled_by.empty()) {
    return absl::InvalidArgumentError(StrCat("slot.filled_by: \"", slot.filled_by,
                                                   "\" given; a new slot is empty (place an object with "
                                                   "UpdateObject instead)"));
  }
  return Write([&]() -> absl::Status {
    if (FindSlot(*database_, slot.label)) {
      return absl::AlreadyExistsError(StrCat("slot.label: a slot ", Quoted(slot.label), " already exists"));
    }
    InsertSlot(*database_, slot);
    return absl::OkStatus();
  });
}

absl::StatusOr<std::pair<Slot, std::int64_t>> SceneStore::UpdateSlot(
    const std::string& label, const std::function<absl::Status(Slot&)>& mutate) {
  Slot updated;
  auto version = Write([&]() -> absl::Status {
    SQLite::Database& db = *database_;
    auto current = FindSlot(db, label);
    if (!current) return NotFound("slot", label);
    updated = *current;
    if (auto status = mutate(updated); !status.ok()) return status;
    if (updated.label != label) {
      return absl::InvalidArgumentError(StrCat("slot.label: cannot change ", Quoted(label), " to ", Quoted(updated.label)));
    }
    if (updated.filled_by != current->filled_by) {
      return absl::InvalidArgumentError(StrCat("slot.filled_by: \"", updated.filled_by,
                                                     "\" differs from the object placed there (\"", current->filled_by,
                                                     "\"); place objects with UpdateObject"));
    }
    if (auto status = model::ValidateSlot(updated, "slot"); !status.ok()) return status;
    SQLite::Statement update(db, "UPDATE slots SET px = ?, py = ?, pz = ?, qx = ?, qy = ?, qz = ?, qw = ? WHERE label = ?");
    update.bind(BindPose(update, 1, updated.pose), label);
    update.exec();
    SQLite::Statement clear(db, "DELETE FROM slot_required_tags WHERE slot_label = ?");
    clear.bind(1, label);
    clear.exec();
    InsertTags(db, "slot_required_tags", "slot_label", label, updated.required_tags);
    return absl::OkStatus();
  });
  if (!version.ok()) return version.status();
  return std::pair{std::move(updated), *version};
}

absl::StatusOr<std::int64_t> SceneStore::DeleteSlot(const std::string& label) {
  return Write([&]() -> absl::Status {
    SQLite::Database& db = *database_;
    auto slot = FindSlot(db, label);
    if (!slot) return NotFound("slot", label);
    if (!slot->filled_by.empty()) {
      return absl::FailedPreconditionError(StrCat("slot ", Quoted(label), " is filled by \"", slot->filled_by,
                                                        "\"; move or delete that object first"));
    }
    SQLite::Statement remove(db, "DELETE FROM slots WHERE label = ?");  // required tags cascade
    remove.bind(1, label);
    remove.exec();
    return absl::OkStatus();
  });
}

absl::StatusOr<std::int64_t> SceneStore::SetRobotConfiguration(const RobotConfiguration& robot) {
  if (auto status = model::ValidateRobotConfiguration(robot, "configuration"); !status.ok()) return status;
  return Write([&]() -> absl::Status {
    WriteRobot(*database_, robot);
    return absl::OkStatus();
  });
}

absl::StatusOr<std::pair<std::vector<Object>, std::int64_t>> SceneStore::RecordTasksDone(
    const std::vector<TaskDoneInScene>& done, const std::function<absl::Status(SQLite::Database&)>& also) {
  for (const TaskDoneInScene& task : done) {
    if (!task.robot) continue;
    if (auto status = model::ValidateRobotConfiguration(*task.robot, "configuration"); !status.ok()) return status;
  }
  std::vector<Object> placed;
  auto version = Write([&]() -> absl::Status {
    placed.clear();
    for (const TaskDoneInScene& task : done) {
      auto object = FindObject(*database_, task.object_id);
      if (!object) return NotFound("object", task.object_id);
      const auto slot = FindSlot(*database_, task.slot_label);
      if (!slot) return NotFound("slot", task.slot_label);
      object->pose = slot->pose;
      object->state = model::ObjectState::kPlaced;
      object->slot_label = task.slot_label;
      if (auto status = model::ValidateObject(*object, "object"); !status.ok()) return status;
      if (auto status = CheckSlotAvailable(*database_, *object, "object"); !status.ok()) return status;
      DeleteObjectRows(*database_, object->id);
      InsertObject(*database_, *object);
      if (task.robot) WriteRobot(*database_, *task.robot);
      placed.push_back(*std::move(object));
    }
    return also(*database_);
  });
  if (!version.ok()) return version.status();
  return std::pair{std::move(placed), *version};
}

absl::StatusOr<std::int64_t> SceneStore::SetHumanState(const HumanState& human) {
  if (auto status = model::ValidateHumanState(human, "human"); !status.ok()) return status;
  return Write([&]() -> absl::Status {
    WriteHuman(*database_, human);
    return absl::OkStatus();
  });
}

}  // namespace tandem::db
