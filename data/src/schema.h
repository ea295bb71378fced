#pragma once

#include <string>

namespace palpa::data {

class SqliteDb;

// The schema version this build migrates to (PRAGMA user_version; 0 is an empty file).
inline constexpr int kSchemaVersion = 6;

// Version 1 as it was first released: the historical starting point of the migrations, kept
// verbatim (tests build a version-1 database from it).
const char* schemaV1Sql();
// Version 1 -> 2: sessions gain score, breakdown, a sample count and their owning process;
// metrics gain a unit; indexes for the listings.
const char* schemaV2Sql();
// Step k (1..kSchemaVersion) of the migrations: version k's own SQL (v1, v2) and the sample
// columns that version added (sample_fields.h, `since`); version 3 adds cg_iterations;
// version 5 rebuilds the samples table keyed (session_id, tick, tool) (samplesRebuildSql).
// Version 6 gives the database a station id and every session a global identity (uuid,
// station_id), back-filled for the sessions already there (schemaV6Sql).
std::string migrationSql(int version);
// Version 5 -> 6: the `station` table (one row, this file's station id) and the sessions' uuid
// and station_id columns, unique by uuid.
std::string schemaV6Sql();
// An SQL expression for a random (version 4) UUID, evaluated afresh per row.
extern const char* const kUuidSql;
std::string samplesRebuildSql();

// Brings the database from its user_version to kSchemaVersion, every step in one transaction.
// Throws LoadError naming the file when the database is newer than this build.
void migrateSchema(SqliteDb& db);

}  // namespace palpa::data
