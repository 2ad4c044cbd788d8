#include "harness/store/internal/schema.h"

#include <iterator>
#include <string>

#include "core/error.h"
#include "harness/store/store.h"

namespace horti::store::internal {
namespace {

constexpr const char* kApplication = "horti-bench results";

// Version 1. harness/store/SCHEMA.md documents every table and column; keep them in step.
constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE meta (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
);
CREATE TABLE runs (
  id               INTEGER PRIMARY KEY,
  run_key          TEXT NOT NULL UNIQUE,
  source           TEXT NOT NULL,
  agent            TEXT NOT NULL,
  model            TEXT NOT NULL,
  prompt_pack      TEXT NOT NULL,
  prompt_pack_hash TEXT NOT NULL,
  mode             TEXT NOT NULL,
  map              TEXT NOT NULL,
  few_shot         INTEGER NOT NULL CHECK (few_shot IN (0, 1)),
  envs             TEXT NOT NULL,
  suite_hash       TEXT NOT NULL,
  seed             INTEGER NOT NULL,
  config_json      TEXT NOT NULL,
  git_commit       TEXT NOT NULL,
  mujoco_version   TEXT NOT NULL,
  created_at       TEXT NOT NULL
);
CREATE TABLE episodes (
  id                INTEGER PRIMARY KEY AUTOINCREMENT,
  run_id            INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  task_id           TEXT NOT NULL,
  repeat            INTEGER NOT NULL,
  env               TEXT NOT NULL,
  category          INTEGER NOT NULL CHECK (category BETWEEN 0 AND 3),
  seed              INTEGER NOT NULL,
  prompt            TEXT NOT NULL,
  subgoals_json     TEXT NOT NULL,
  suite_hash        TEXT NOT NULL,
  operator          TEXT NOT NULL,
  extra_json        TEXT NOT NULL,
  started_at        TEXT NOT NULL,
  finished          INTEGER NOT NULL DEFAULT 0 CHECK (finished IN (0, 1)),
  termination       TEXT,
  success           INTEGER CHECK (success IN (0, 1)),
  completion        REAL CHECK (completion BETWEEN 0 AND 1),
  tool_calls        INTEGER,
  traveled_m        REAL,
  prompt_tokens     INTEGER,
  completion_tokens INTEGER,
  total_tokens      INTEGER,
  wall_s            REAL,
  error             TEXT,
  finished_at       TEXT,
  UNIQUE (run_id, task_id, repeat)
);
CREATE TABLE subgoals (
  episode_id  INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  idx         INTEGER NOT NULL,
  kind        TEXT NOT NULL,
  description TEXT NOT NULL,
  state       TEXT NOT NULL CHECK (state IN ('pending', 'achieved', 'skipped')),
  step        INTEGER,
  PRIMARY KEY (episode_id, idx)
);
CREATE TABLE steps (
  episode_id        INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  idx               INTEGER NOT NULL,
  tool              TEXT NOT NULL,
  arguments_json    TEXT NOT NULL,
  reasoning         TEXT NOT NULL,
  status            TEXT NOT NULL,
  result_text       TEXT NOT NULL,
  ok                INTEGER NOT NULL CHECK (ok IN (0, 1)),
  latency_ms        REAL NOT NULL,
  x_m               REAL NOT NULL,
  y_m               REAL NOT NULL,
  yaw_deg           REAL NOT NULL,
  traveled_m        REAL NOT NULL,
  prompt_tokens     INTEGER NOT NULL,
  completion_tokens INTEGER NOT NULL,
  PRIMARY KEY (episode_id, idx)
);
CREATE TABLE blobs (
  sha256 TEXT PRIMARY KEY,
  mime   TEXT NOT NULL,
  size   INTEGER NOT NULL,
  bytes  BLOB NOT NULL
);
CREATE TABLE captures (
  id                INTEGER PRIMARY KEY,
  episode_id        INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  step              INTEGER NOT NULL,
  blob_sha256       TEXT NOT NULL REFERENCES blobs(sha256),
  ground_truth_json TEXT NOT NULL
);
CREATE INDEX captures_by_episode ON captures(episode_id);
CREATE TABLE model_calls (
  id                INTEGER PRIMARY KEY,
  request_hash      TEXT NOT NULL,
  repeat            INTEGER NOT NULL,
  model             TEXT NOT NULL,
  request_json      TEXT NOT NULL,
  response_json     TEXT NOT NULL,
  http_status       INTEGER NOT NULL,
  latency_ms        REAL NOT NULL,
  prompt_tokens     INTEGER NOT NULL,
  completion_tokens INTEGER NOT NULL,
  episode_id        INTEGER REFERENCES episodes(id) ON DELETE SET NULL,
  created_at        TEXT NOT NULL,
  UNIQUE (request_hash, repeat)
);
CREATE INDEX model_calls_by_episode ON model_calls(episode_id);
)sql";

// The column `column` of the first row `sql` returns; 0 when it returns none.
int64_t QueryInt(Database& db, const char* sql, const char* column) {
  Statement s(db, sql);
  return s.Step() ? s.Int(column) : 0;
}

// Migrations from version v to v + 1 (kMigrations[v - 1]), applied in order inside one
// transaction. A new database is created as version 1 and then migrated, so a new file and a
// migrated one have the same schema.
constexpr const char* kMigrations[] = {
    // 1 -> 2: the record of attempts that ended without a scored outcome and were run again.
    R"sql(
CREATE TABLE retried_attempts (
  id                INTEGER PRIMARY KEY,
  run_id            INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  task_id           TEXT NOT NULL,
  repeat            INTEGER NOT NULL,
  termination       TEXT NOT NULL,
  error             TEXT,
  tool_calls        INTEGER,
  prompt_tokens     INTEGER,
  completion_tokens INTEGER,
  wall_s            REAL,
  started_at        TEXT NOT NULL,
  finished_at       TEXT,
  retried_at        TEXT NOT NULL
);
CREATE INDEX retried_attempts_by_key ON retried_attempts(run_id, task_id, repeat);
)sql",
    // 2 -> 3: the shortest path achieving an episode's navigation subgoals (SPL's reference).
    R"sql(
ALTER TABLE episodes ADD COLUMN shortest_m REAL;
)sql",
    // 3 -> 4: a run's label (`run --label`), free text naming the variant.
    R"sql(
ALTER TABLE runs ADD COLUMN label TEXT NOT NULL DEFAULT '';
)sql",
    // 4 -> 5: the matrices of `horti-bench sweep`, by sweep name.
    R"sql(
CREATE TABLE sweeps (
  name        TEXT PRIMARY KEY,
  matrix_hash TEXT NOT NULL,
  matrix_json TEXT NOT NULL,
  created_at  TEXT NOT NULL,
  updated_at  TEXT NOT NULL
);
)sql",
};
static_assert(std::size(kMigrations) == kSchemaVersion - 1, "one migration per schema version");

void CreateSchema(Database& db) {
  db.Exec(kSchemaV1);
  for (const char* step : kMigrations) db.Exec(step);
  Statement meta(db, "INSERT INTO meta (key, value) VALUES (?, ?)");
  meta.Bind(1, "application").Bind(2, kApplication).Run();
  meta.Reset();
  meta.Bind(1, "schema_version").Bind(2, std::to_string(kSchemaVersion)).Run();
  db.Exec("PRAGMA user_version = " + std::to_string(kSchemaVersion));
}

// The schema version of a database that has tables, after checking it is one of ours.
int CheckedVersion(Database& db) {
  const int64_t has_meta = QueryInt(
      db, "SELECT count(*) AS n FROM sqlite_master WHERE type = 'table' AND name = 'meta'", "n");
  std::string application;
  if (has_meta != 0) {
    Statement s(db, "SELECT value FROM meta WHERE key = 'application'");
    if (s.Step()) application = s.Text("value");
  }
  if (application != kApplication) {
    throw InputError(db.path(), "",
                     "not a horti-bench results database (it has tables but no meta table "
                     "saying application = '" +
                         std::string(kApplication) + "')");
  }
  const int version = static_cast<int>(QueryInt(db, "PRAGMA user_version", "user_version"));
  if (version > kSchemaVersion) {
    throw InputError(db.path(), "schema version",
                     "the database has schema " + std::to_string(version) +
                         ", newer than this build reads (" + std::to_string(kSchemaVersion) +
                         "); use a newer horti-bench");
  }
  if (version < 1) {
    throw InputError(db.path(), "schema version",
                     "unknown schema version " + std::to_string(version));
  }
  return version;
}

void Migrate(Database& db, int from_version) {
  for (int v = from_version; v < kSchemaVersion; ++v) db.Exec(kMigrations[v - 1]);
  db.Exec("UPDATE meta SET value = '" + std::to_string(kSchemaVersion) +
          "' WHERE key = 'schema_version'");
  db.Exec("PRAGMA user_version = " + std::to_string(kSchemaVersion));
}

}  // namespace

int PrepareSchema(Database& db, bool writable) {
  sqlite3_busy_timeout(db.handle(), 60000);
  // Reading the schema first surfaces a file that is not a database (or is corrupt) before
  // anything could be written to it.
  const int64_t tables = QueryInt(db, "SELECT count(*) AS n FROM sqlite_master", "n");
  db.Exec("PRAGMA foreign_keys = ON");
  if (!writable) {
    if (tables == 0) throw InputError(db.path(), "", "an empty database, not horti-bench results");
    return CheckedVersion(db);
  }
  if (tables != 0) CheckedVersion(db);  // refuse a foreign file before switching its journal
  {
    Statement wal(db, "PRAGMA journal_mode = WAL");
    if (!wal.Step() || wal.Text("journal_mode") != "wal") {
      throw InternalError(db.path() + ": cannot switch the database to WAL journal mode");
    }
  }
  // In WAL mode NORMAL is durable against a killed process (not a power cut) and much faster.
  db.Exec("PRAGMA synchronous = NORMAL");
  // Another process may create or migrate the schema at the same moment: decide under the lock.
  Transaction tx(db);
  if (QueryInt(db, "SELECT count(*) AS n FROM sqlite_master", "n") == 0) {
    CreateSchema(db);
  } else {
    const int version = CheckedVersion(db);
    if (version < kSchemaVersion) Migrate(db, version);
  }
  tx.Commit();
  return kSchemaVersion;
}

}  // namespace horti::store::internal
