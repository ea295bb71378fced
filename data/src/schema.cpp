#include "schema.h"

#include <string>

#include "palpa/core/load_error.h"
#include "palpa/data/sample_fields.h"
#include "sqlite_db.h"

namespace palpa::data {

// Lengths in mm, forces in mN, torques in mN*mm, times in s unless the name says otherwise.
// Doubles are REAL (8-byte IEEE), so a replay reads back exactly what was rendered; the sample
// clock is kept as t_s REAL rather than integer microseconds for the same reason (replay
// derives velocities from it). NaN is stored as NULL, hence no NOT NULL on the doubles.
const char* schemaV1Sql() {
  return R"sql(
CREATE TABLE trainees (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  created TEXT NOT NULL
);
CREATE TABLE organs (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL,
  parameters TEXT NOT NULL
);
CREATE TABLE scenarios (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL,
  definition TEXT NOT NULL
);
CREATE TABLE sessions (
  id INTEGER PRIMARY KEY,
  trainee_id INTEGER NOT NULL REFERENCES trainees(id),
  scenario_id INTEGER REFERENCES scenarios(id),
  organ_id INTEGER NOT NULL REFERENCES organs(id),
  device TEXT NOT NULL,
  app_version TEXT NOT NULL,
  parameters TEXT NOT NULL,
  started TEXT NOT NULL,
  ended TEXT,
  status TEXT NOT NULL CHECK (status IN ('running', 'completed', 'interrupted', 'failed'))
);
CREATE TABLE samples (
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  tick INTEGER NOT NULL,
  t_s REAL,
  x_mm REAL, y_mm REAL, z_mm REAL,
  qw REAL, qx REAL, qy REAL, qz REAL,
  buttons INTEGER NOT NULL,
  fx_mN REAL, fy_mN REAL, fz_mN REAL,
  tx_mNmm REAL, ty_mNmm REAL, tz_mNmm REAL,
  sim_fx_mN REAL, sim_fy_mN REAL, sim_fz_mN REAL,
  sim_tx_mNmm REAL, sim_ty_mNmm REAL, sim_tz_mNmm REAL,
  tool_state INTEGER NOT NULL,
  tool_events INTEGER NOT NULL,
  safety_events INTEGER NOT NULL,
  max_strain REAL,
  period_us REAL,
  busy_us REAL,
  grasp_id INTEGER NOT NULL,
  PRIMARY KEY (session_id, tick)
) WITHOUT ROWID;
CREATE TABLE events (
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  t_us INTEGER NOT NULL,
  kind TEXT NOT NULL,
  detail TEXT NOT NULL DEFAULT ''
);
CREATE TABLE metrics (
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  name TEXT NOT NULL,
  value REAL,
  UNIQUE (session_id, name)
);
)sql";
}

// owner_*: the process recording a running session (see process_identity.h), so that opening
// the database marks a session interrupted only once that process is gone.
const char* schemaV2Sql() {
  return R"sql(
ALTER TABLE sessions ADD COLUMN score REAL CHECK (score IS NULL OR (score >= 0 AND score <= 100));
ALTER TABLE sessions ADD COLUMN breakdown TEXT;
ALTER TABLE sessions ADD COLUMN sample_count INTEGER NOT NULL DEFAULT 0;
ALTER TABLE sessions ADD COLUMN owner_pid INTEGER;
ALTER TABLE sessions ADD COLUMN owner_start INTEGER;
ALTER TABLE sessions ADD COLUMN owner_boot TEXT;
UPDATE sessions SET sample_count = (SELECT count(*) FROM samples WHERE session_id = sessions.id);
ALTER TABLE metrics ADD COLUMN unit TEXT NOT NULL DEFAULT '';
CREATE INDEX sessions_by_trainee ON sessions (trainee_id, started);
CREATE INDEX sessions_by_status ON sessions (status);
CREATE INDEX events_by_session ON events (session_id, t_us);
CREATE INDEX organs_by_name ON organs (name);
CREATE INDEX scenarios_by_name ON scenarios (name);
)sql";
}

// Version 4 -> 5: the samples of a two-handed session are one row per hand and tick, keyed
// (session_id, tick, tool). SQLite cannot change a primary key in place, so the table is built
// anew with every described column up to version 5, in their order, the rows copied over as
// the left hand's (tool 0), and the old table dropped.
std::string samplesRebuildSql() {
  std::string columns, copied;
  for (const SampleField& field : kSampleFields) {
    if (field.since > 5) continue;
    columns += std::string("  ") + field.column +
               (field.kind == SampleKind::Real ? " REAL"
                : field.since == 1             ? " INTEGER NOT NULL"
                                               : " INTEGER NOT NULL DEFAULT 0") +
               ",\n";
    if (field.since < 5) copied += std::string(", ") + field.column;
  }
  return "CREATE TABLE samples_v5 (\n  session_id INTEGER NOT NULL REFERENCES sessions(id),\n" +
         columns + "  PRIMARY KEY (session_id, tick, tool)\n) WITHOUT ROWID;\n" +
         "INSERT INTO samples_v5 (session_id" + copied + ") SELECT session_id" + copied +
         " FROM samples;\nDROP TABLE samples;\nALTER TABLE samples_v5 RENAME TO samples;\n";
}

// 128 random bits with the version (4) and variant (10xx) set, as 8-4-4-4-12 hex digits.
const char* const kUuidSql =
    "lower(hex(randomblob(4)) || '-' || hex(randomblob(2)) || '-4' || "
    "substr(hex(randomblob(2)), 2) || '-' || substr('89ab', 1 + (abs(random()) % 4), 1) || "
    "substr(hex(randomblob(2)), 2) || '-' || hex(randomblob(6)))";

// A session keeps the station that recorded it even if its file moves: a centre server tells
// stations apart by it, and the uuid names the session across all of them.
std::string schemaV6Sql() {
  return std::string(R"sql(
CREATE TABLE station (
  only_row INTEGER PRIMARY KEY CHECK (only_row = 1),
  id TEXT NOT NULL
);
INSERT INTO station (only_row, id) VALUES (1, )sql") +
         kUuidSql + R"sql();
ALTER TABLE sessions ADD COLUMN uuid TEXT;
ALTER TABLE sessions ADD COLUMN station_id TEXT;
UPDATE sessions SET uuid = )sql" +
         kUuidSql + R"sql(, station_id = (SELECT id FROM station);
CREATE UNIQUE INDEX sessions_by_uuid ON sessions (uuid);
)sql";
}

std::string migrationSql(int version) {
  if (version == 5) return samplesRebuildSql();
  if (version == 6) return schemaV6Sql();
  std::string sql = version == 1 ? schemaV1Sql() : version == 2 ? schemaV2Sql() : "";
  if (version == 1) return sql;  // version 1's columns are in its table verbatim
  // A column added later may not be NOT NULL without a default: the old rows get 0 or NULL.
  for (const SampleField& field : kSampleFields) {
    if (field.since != version) continue;
    sql += std::string("ALTER TABLE samples ADD COLUMN ") + field.column +
           (field.kind == SampleKind::Integer ? " INTEGER NOT NULL DEFAULT 0;\n" : " REAL;\n");
  }
  return sql;
}

namespace {

void refuseNewer(const SqliteDb& db, std::int64_t version) {
  if (version > kSchemaVersion) {
    throw LoadError(db.path(), 0,
                    "the database has schema version " + std::to_string(version) +
                        ", newer than this build's " + std::to_string(kSchemaVersion) +
                        ": open it with a newer palpa");
  }
}

}  // namespace

void migrateSchema(SqliteDb& db) {
  std::int64_t version = db.pragmaInt("user_version", "reading the schema version");
  refuseNewer(db, version);
  if (version == kSchemaVersion) return;
  SqliteTransaction transaction(db, "migrating the schema");
  // Another process may have migrated between the read above and taking the write lock.
  version = db.pragmaInt("user_version", "reading the schema version");
  refuseNewer(db, version);
  if (version < 0) {
    throw LoadError(db.path(), 0,
                    "the database has a negative schema version " + std::to_string(version));
  }
  for (int step = static_cast<int>(version) + 1; step <= kSchemaVersion; ++step) {
    db.exec(migrationSql(step), "migrating the schema to version " + std::to_string(step));
  }
  // user_version lives in the file's header, which the transaction covers: all or nothing.
  db.exec("PRAGMA user_version = " + std::to_string(kSchemaVersion), "setting the schema version");
  transaction.commit();
}

}  // namespace palpa::data
