#pragma once

#include "harness/store/internal/sqlite.h"

namespace horti::store::internal {

// Checks that `db` is a horti-bench results database this build can use, creating the schema in a
// new (empty) file and migrating an older one when `writable`. Sets the connection's busy timeout,
// foreign keys and (writable) the WAL journal. Throws InputError naming the file for a file that
// is not a SQLite database, is corrupt, belongs to another application, or has a schema version
// this build cannot read; in every such case the file is left as it was. Returns the schema version
// the database has now (kSchemaVersion when writable; read-only ones are read as they are).
int PrepareSchema(Database& db, bool writable);

}  // namespace horti::store::internal
