#pragma once
// Numbered schema migrations, tracked in SQLite's user_version.

#include "SQLiteCpp/Database.h"
#include "absl/status/status.h"

namespace tandem::db {

// The schema version this build writes and reads.
int LatestSchemaVersion();

// SQLite's application_id of a Tandem database ("TAND"), so that another program's file is told apart.
inline constexpr int kApplicationId = 0x54414e44;

// Reads only, changes nothing: OK for an empty file (a new database) and for a Tandem database of this
// build's schema version or older (also one written before application_id was set: it has the `cell`
// table); FAILED_PRECONDITION naming what was found for another application's database or a newer
// schema. Callers check it before switching the journal mode or migrating.
absl::Status CheckIsTandemDatabase(SQLite::Database& database);

// Brings the database to LatestSchemaVersion(), one migration per transaction, and marks it with
// kApplicationId. Fails with FAILED_PRECONDITION when the file was written by a newer build (its
// user_version is ahead).
absl::Status Migrate(SQLite::Database& database);

}  // namespace tandem::db
