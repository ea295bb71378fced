#pragma once

// The centre server's PostgreSQL database: the sessions the stations upload, their samples,
// events and metrics, and the roles that may read and write them. Its schema is versioned
// like the stations' SQLite one: a schema_version table, each migration in one transaction,
// a database newer than the build refused.
#include <cstddef>
#include <memory>
#include <string>

namespace palpa::centre {

// The schema version this build writes; migrate() brings an older database up to it.
inline constexpr int kCentreSchemaVersion = 2;

// The most samples one row of sample_blocks holds (version 2): a second of one hand at 1 kHz.
inline constexpr std::size_t kSamplesPerBlock = 1000;

// The SQL that takes a version `version - 1` database to `version` (1..kCentreSchemaVersion).
// The samples' columns are generated from data's kSampleFields.
std::string centreMigrationSql(int version);

// `url` without its password (user:password@ in a URL, password=... in a URL's query or in a
// key=value string), for error messages and logs.
std::string redactedUrl(const std::string& url);
// `text` on one line: each run of newlines, tabs and spaces as one space, none at the ends
// (libpq's messages span lines: "...failed: ...\n\tIs the server running...?").
std::string oneLine(const std::string& text);

// One connection to the centre database. Throws palpa::LoadError, naming the server's URL
// without password, on every failure (cannot connect, migration failed, database too new).
class CentreDb {
 public:
  // `url` is a libpq connection string, usually a URL (postgresql://host:port/db?user=...).
  // A password in it is refused: libpq reads one from ~/.pgpass, PGPASSFILE or PGPASSWORD,
  // so it never appears on a command line or in a process listing.
  explicit CentreDb(const std::string& url);
  ~CentreDb();
  CentreDb(const CentreDb&) = delete;
  CentreDb& operator=(const CentreDb&) = delete;

  // The database's schema version, 0 when it has never been migrated.
  int schemaVersion();
  // Applies the migrations from schemaVersion() to kCentreSchemaVersion, each in its own
  // transaction; nothing to do when already there. Needs a role that owns the database's
  // public schema and may create roles (CREATEROLE): version 1 creates the group roles
  // palpa_station, palpa_instructor and palpa_worker if absent.
  void migrate();

  // The URL, without password.
  const std::string& url() const { return m_url; }

 private:
  struct Connection;
  std::string m_url;
  std::unique_ptr<Connection> m_connection;
};

}  // namespace palpa::centre
