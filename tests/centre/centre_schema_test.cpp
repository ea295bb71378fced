// The centre database on a real PostgreSQL server: migrations (fresh, twice, refusing a newer
// database), the samples table generated from kSampleFields, the roles' limits (the worker
// cannot write samples, a station cannot insert another station's session), hostile names
// stored verbatim through bound parameters, passwords kept out of URLs and error messages,
// and the server stopped and started again under a connection.
#include "palpa/centre/centre_schema.h"

#include <gtest/gtest.h>

#include <cctype>
#include <memory>
#include <pqxx/pqxx>
#include <string>
#include <vector>

#include "palpa/core/load_error.h"
#include "palpa/data/sample_fields.h"
#include "postgres_server.h"

namespace palpa::centre {
namespace {

using test::PostgresServer;

constexpr const char* kStationASession = "00000000-0000-4000-8000-00000000000a";
constexpr const char* kStationBSession = "00000000-0000-4000-8000-00000000000b";

// One server for the suite (initdb takes seconds); each test has a database of its own.
class CentreSchemaTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { s_server = std::make_unique<PostgresServer>(); }
  static void TearDownTestSuite() { s_server.reset(); }

  void SetUp() override {
    ASSERT_NE(s_server, nullptr) << "no PostgreSQL server: see SetUpTestSuite's error above";
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    m_database = "t_";
    for (char c : std::string(info->name())) m_database += static_cast<char>(std::tolower(c));
    pqxx::connection admin(s_server->url());
    pqxx::nontransaction n(admin);
    n.exec0("DROP DATABASE IF EXISTS " + m_database);
    n.exec0("CREATE DATABASE " + m_database);
  }

  std::string url(const std::string& user = "postgres") const {
    return s_server->url(m_database, user);
  }

  // A station, a trainee and a session of it with one sample, written as the owner
  // (Without the sample when `withSample` is false: a version 1 database has no blocks.)
  static void addSession(pqxx::connection& c, const std::string& station, const std::string& uuid,
                         bool withSample = true) {
    pqxx::work w(c);
    w.exec_params0("INSERT INTO stations (id, name) VALUES ($1, $1) ON CONFLICT DO NOTHING",
                   station);
    const auto trainee = w.exec_params1(
        "INSERT INTO trainees (name) VALUES ($1) ON CONFLICT (name) DO UPDATE SET name = $1 "
        "RETURNING id",
        "trainee of " + station);
    w.exec_params0(insertSessionSql(), uuid, station, trainee[0].as<long long>());
    if (withSample) w.exec_params0(insertBlockSql(), uuid);
    w.commit();
  }

  // Block `block` of one sample, every column 0, of the session $1.
  static std::string insertBlockSql(int block = 0) {
    std::string columns = "session_uuid, block, sample_count",
                values = "$1, " + std::to_string(block) + ", 1";
    for (const data::SampleField& field : data::kSampleFields) {
      columns += std::string(", ") + field.column;
      values += ", '{0}'";
    }
    return "INSERT INTO sample_blocks (" + columns + ") VALUES (" + values + ")";
  }

  static std::string insertSessionSql() {
    return "INSERT INTO sessions (uuid, station_id, trainee_id, organ_name, organ_parameters, "
           "device, app_version, parameters, started, status) VALUES ($1, $2, $3, 'liver', "
           "'{}', 'scripted', '0.1.0', '{}', now(), 'completed')";
  }

  static std::unique_ptr<PostgresServer> s_server;
  std::string m_database;
};

std::unique_ptr<PostgresServer> CentreSchemaTest::s_server;

TEST_F(CentreSchemaTest, FreshDatabaseMigratesToCurrentVersion) {
  CentreDb db(url());
  EXPECT_EQ(db.schemaVersion(), 0);
  db.migrate();
  EXPECT_EQ(db.schemaVersion(), kCentreSchemaVersion);

  pqxx::connection c(url());
  pqxx::work w(c);
  for (const char* table : {"stations", "station_logins", "trainees", "sessions", "samples",
                            "events", "metrics", "schema_version"}) {
    EXPECT_TRUE(w.exec_params1("SELECT to_regclass($1) IS NOT NULL", table)[0].as<bool>()) << table;
  }
  for (const char* role : {"palpa_station", "palpa_instructor", "palpa_worker"}) {
    const pqxx::row r = w.exec_params1(
        "SELECT count(*), bool_or(rolcanlogin) FROM pg_roles WHERE rolname = $1", role);
    EXPECT_EQ(r[0].as<int>(), 1) << role;
    EXPECT_FALSE(r[1].as<bool>()) << role << " is a group role: NOLOGIN";
  }
  EXPECT_EQ(w.exec1("SELECT count(*) FROM schema_version")[0].as<int>(), 1);
}

TEST_F(CentreSchemaTest, MigratingTwiceIsANoOp) {
  CentreDb(url()).migrate();
  pqxx::connection c(url());
  addSession(c, "a", kStationASession);
  // The tables, indexes, policies, grants, rows and version: none changes on a second run.
  const auto snapshot = [&] {
    pqxx::work w(c);
    return w
        .exec1(
            "SELECT (SELECT count(*) FROM pg_class WHERE relnamespace = 'public'::regnamespace)"
            "::text || ' ' || (SELECT count(*) FROM pg_policies)::text || ' ' || "
            "(SELECT count(*) FROM information_schema.role_table_grants)::text || ' ' || "
            "(SELECT count(*) FROM samples)::text || ' ' || "
            "(SELECT version FROM schema_version)::text")[0]
        .as<std::string>();
  };
  const std::string before = snapshot();
  CentreDb again(url());
  again.migrate();
  again.migrate();
  EXPECT_EQ(again.schemaVersion(), kCentreSchemaVersion);
  EXPECT_EQ(snapshot(), before);
}

// A version 1 centre, a row a sample, brought to version 2: every sample moved into blocks of
// kSamplesPerBlock in (tick, tool) order, whatever order the rows were stored in, and read back
// through the view as it was, NULLs included; a deleted session's leftover rows dropped.
TEST_F(CentreSchemaTest, AVersionOneDatabasesSamplesMoveIntoBlocksUnchanged) {
  pqxx::connection c(url());
  {
    pqxx::work w(c);
    w.exec0(centreMigrationSql(1));
    w.exec0("UPDATE schema_version SET version = 1");
    w.commit();
  }
  addSession(c, "a", kStationASession, false);
  addSession(c, "b", kStationBSession, false);
  // Sample g of a session is tick g / 2 of hand g % 2; every other column a value of g and
  // of the column's place k; t_s NULL at g = 7.
  std::string columns = "session_uuid", values = "$1";
  for (int k = 0; k < data::kSampleFieldCount; ++k) {
    const data::SampleField& field = data::kSampleFields[k];
    const std::string column = field.column;
    columns += ", " + column;
    values += column == "tick"   ? ", g / 2"
              : column == "tool" ? ", g % 2"
              : column == "t_s"  ? ", CASE WHEN g = 7 THEN NULL ELSE g * 0.001 END"
              : field.kind == data::SampleKind::Integer ? ", g * 37 + " + std::to_string(k)
                                                        : ", g + " + std::to_string(k) + " / 64.0";
  }
  {
    pqxx::work w(c);
    const std::string insert = "INSERT INTO samples (" + columns + ") SELECT " + values +
                               " FROM generate_series(0, $2 - 1) g ORDER BY random()";
    w.exec_params0(insert, kStationASession, 2500);
    w.exec_params0(insert, kStationBSession, 10);
    w.commit();
  }
  {
    // Samples of a session deleted since (version 1 had no foreign key): not moved.
    const char* dead = "00000000-0000-4000-8000-00000000dead";
    addSession(c, "a", dead, false);
    pqxx::work w(c);
    w.exec_params0(
        "INSERT INTO samples (" + columns + ") SELECT " + values + " FROM generate_series(0, 4) g",
        dead);
    w.exec_params0("DELETE FROM sessions WHERE uuid = $1", dead);
    EXPECT_EQ(w.exec1("SELECT count(*) FROM samples")[0].as<int>(), 2515);
    w.commit();
  }
  CentreDb db(url());
  db.migrate();
  EXPECT_EQ(db.schemaVersion(), kCentreSchemaVersion);
  pqxx::work w(c);
  EXPECT_EQ(w.exec1("SELECT string_agg(block || ':' || sample_count || ':' || tick[1], ' ' "
                    "ORDER BY session_uuid, block) FROM sample_blocks")[0]
                .as<std::string>(),
            "0:1000:0 1:1000:500 2:500:1000 0:10:0");
  // A session deleted now takes its blocks with it.
  EXPECT_EQ(w.exec_params("DELETE FROM sessions WHERE uuid = $1", kStationBSession).affected_rows(),
            1u);
  EXPECT_EQ(w.exec_params1("SELECT count(*) FROM sample_blocks WHERE session_uuid = $1",
                           kStationBSession)[0]
                .as<int>(),
            0);
  const pqxx::result rows =
      w.exec_params("SELECT " + data::sampleColumnList() +
                        " FROM samples WHERE session_uuid = $1 ORDER BY tick, tool",
                    kStationASession);
  ASSERT_EQ(rows.size(), 2500u);
  for (int g = 0; g < 2500; ++g) {
    const pqxx::row row = rows[g];
    for (int k = 0; k < data::kSampleFieldCount; ++k) {
      const data::SampleField& field = data::kSampleFields[k];
      const std::string column = field.column;
      if (column == "tick") {
        ASSERT_EQ(row[k].as<long long>(), g / 2);
      } else if (column == "tool") {
        ASSERT_EQ(row[k].as<long long>(), g % 2);
      } else if (column == "t_s") {
        ASSERT_EQ(row[k].is_null(), g == 7) << g;
        if (g != 7) {
          ASSERT_DOUBLE_EQ(row[k].as<double>(), g * 0.001);
        }
      } else if (field.kind == data::SampleKind::Integer) {
        ASSERT_EQ(row[k].as<long long>(), g * 37 + k) << column;
      } else {
        ASSERT_EQ(row[k].as<double>(), g + k / 64.0) << column;  // exact in binary
      }
    }
  }
}

TEST_F(CentreSchemaTest, NewerDatabaseIsRefusedNamingIt) {
  CentreDb(url()).migrate();
  {
    pqxx::connection c(url());
    pqxx::work w(c);
    w.exec0("UPDATE schema_version SET version = " + std::to_string(kCentreSchemaVersion + 1));
    w.commit();
  }
  CentreDb db(url());
  const std::string newer = "schema version " + std::to_string(kCentreSchemaVersion + 1);
  try {
    db.migrate();
    FAIL() << "a newer database was migrated";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find(newer), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("newer than this build"), std::string::npos) << e.what();
    EXPECT_EQ(e.file(), url());
  }
  EXPECT_THROW(db.schemaVersion(), LoadError);
  // Left as it was.
  pqxx::connection c(url());
  pqxx::work w(c);
  EXPECT_EQ(w.exec1("SELECT version FROM schema_version")[0].as<int>(), kCentreSchemaVersion + 1);
}

TEST_F(CentreSchemaTest, SamplesColumnsAreTheSampleFields) {
  CentreDb(url()).migrate();
  pqxx::connection c(url());
  pqxx::work w(c);
  // The view a reader sees, a row a sample: kSampleFields' columns with their types.
  const pqxx::result columns = w.exec(
      "SELECT column_name, data_type FROM information_schema.columns "
      "WHERE table_name = 'samples' ORDER BY ordinal_position");
  ASSERT_EQ(columns.size(), std::size(data::kSampleFields) + 1);
  EXPECT_EQ(columns[0][0].as<std::string>(), "session_uuid");
  // The blocks it is made of: an array a column, none of them NULL.
  const pqxx::result arrays = w.exec(
      "SELECT column_name, udt_name, is_nullable FROM information_schema.columns "
      "WHERE table_name = 'sample_blocks' ORDER BY ordinal_position");
  ASSERT_EQ(arrays.size(), std::size(data::kSampleFields) + 3);
  EXPECT_EQ(arrays[1][0].as<std::string>(), "block");
  EXPECT_EQ(arrays[2][0].as<std::string>(), "sample_count");
  for (std::size_t k = 0; k < std::size(data::kSampleFields); ++k) {
    const data::SampleField& field = data::kSampleFields[k];
    std::string lower = field.column;
    for (char& ch : lower) ch = static_cast<char>(std::tolower(ch));
    const bool real = field.kind == data::SampleKind::Real;
    const pqxx::row column = columns[static_cast<pqxx::result::size_type>(k + 1)];
    EXPECT_EQ(column[0].as<std::string>(), lower);
    EXPECT_EQ(column[1].as<std::string>(), real ? "double precision" : "bigint") << lower;
    const pqxx::row array = arrays[static_cast<pqxx::result::size_type>(k + 3)];
    EXPECT_EQ(array[0].as<std::string>(), lower);
    EXPECT_EQ(array[1].as<std::string>(), real ? "_float8" : "_int8") << lower;
    EXPECT_EQ(array[2].as<std::string>(), "NO") << lower;
  }
  const pqxx::result key = w.exec(
      "SELECT a.attname FROM pg_index i JOIN pg_attribute a ON a.attrelid = i.indrelid AND "
      "a.attnum = ANY(i.indkey) WHERE i.indrelid = 'sample_blocks'::regclass AND i.indisprimary "
      "ORDER BY array_position(i.indkey::int2[], a.attnum)");
  ASSERT_EQ(key.size(), 2u);
  EXPECT_EQ(key[0][0].as<std::string>(), "session_uuid");
  EXPECT_EQ(key[1][0].as<std::string>(), "block");
}

// A block whose arrays disagree with its count, or an integer column with a NULL, is refused:
// the view would pad the short arrays with NULLs, or give a tick of NULL.
TEST_F(CentreSchemaTest, ABlockIsRefusedUnlessItsArraysAreItsCountLongAndItsIntegersAreSet) {
  CentreDb(url()).migrate();
  pqxx::connection c(url());
  addSession(c, "a", kStationASession);
  const std::string good = insertBlockSql();
  const auto refused = [&](const std::string& from, const std::string& to) {
    std::string sql = good;
    sql.replace(sql.find(from), from.size(), to);
    pqxx::work w(c);
    EXPECT_THROW(w.exec_params0(sql, kStationASession), pqxx::check_violation) << sql;
  };
  refused("$1, 0, 1", "$1, 1, 2");                   // two samples said, one given
  refused("$1, 0, 1, '{0}'", "$1, 1, 1, '{0,1}'");   // a tick too many
  refused("$1, 0, 1, '{0}'", "$1, 1, 1, '{NULL}'");  // no tick
  refused("$1, 0, 1", "$1, -1, 1");                  // a negative block
  // A NULL double is a NaN the station stored: kept.
  std::string nan = good;
  const std::string firstReal = "'{0}', '{0}', '{0}'";  // tick, tool, t_s
  nan.replace(nan.find(firstReal), firstReal.size(), "'{1}', '{0}', '{NULL}'");
  nan.replace(nan.find("$1, 0, 1"), 8, "$1, 1, 1");
  pqxx::work w(c);
  w.exec_params0(nan, kStationASession);
  EXPECT_EQ(w.exec1("SELECT count(*) FROM samples WHERE t_s IS NULL")[0].as<int>(), 1);
  EXPECT_EQ(w.exec1("SELECT count(*) FROM samples")[0].as<int>(), 2);
}

TEST_F(CentreSchemaTest, WorkerCannotUpdateOrDeleteSamples) {
  CentreDb(url()).migrate();
  pqxx::connection c(url());
  addSession(c, "a", kStationASession);
  {
    pqxx::work w(c);
    w.exec0("SET LOCAL ROLE palpa_worker");
    EXPECT_THROW(w.exec0("UPDATE sample_blocks SET fx_mN = '{1}'"), pqxx::insufficient_privilege);
  }
  {
    pqxx::work w(c);
    w.exec0("SET LOCAL ROLE palpa_worker");
    EXPECT_THROW(w.exec0("DELETE FROM sample_blocks"), pqxx::insufficient_privilege);
  }
  {
    // Nor through the view, which no one may write.
    pqxx::work w(c);
    w.exec0("SET LOCAL ROLE palpa_worker");
    EXPECT_THROW(w.exec0("UPDATE samples SET fx_mN = 1"), pqxx::sql_error);
  }
  {
    pqxx::work w(c);
    w.exec0("SET LOCAL ROLE palpa_worker");
    EXPECT_THROW(w.exec0("UPDATE sessions SET device = 'x'"), pqxx::insufficient_privilege);
  }
  {
    pqxx::work w(c);
    w.exec0("SET LOCAL ROLE palpa_worker");
    EXPECT_THROW(w.exec0("DELETE FROM sessions"), pqxx::insufficient_privilege);
  }
  // What it may do: read the samples, score a session and hold its lease.
  pqxx::work w(c);
  w.exec0("SET LOCAL ROLE palpa_worker");
  EXPECT_EQ(w.exec1("SELECT count(*) FROM samples")[0].as<int>(), 1);
  const pqxx::result scored = w.exec_params(
      "UPDATE sessions SET score = 87.5, breakdown = '{\"force\": 1}', scored_at = now(), "
      "claimed_by = 'worker-1', claimed_until = now() + interval '1 minute' WHERE uuid = $1",
      kStationASession);
  EXPECT_EQ(scored.affected_rows(), 1u);
}

TEST_F(CentreSchemaTest, StationCannotInsertAnotherStationsSession) {
  CentreDb(url()).migrate();
  pqxx::connection owner(url());
  addSession(owner, "a", kStationASession);
  long long trainee = 0;
  {
    pqxx::work w(owner);
    // Login roles belong to the cluster: made once, whichever test database runs first.
    w.exec0(
        "DO $$ BEGIN IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = 'station_b_login') "
        "THEN CREATE ROLE station_b_login LOGIN IN ROLE palpa_station; END IF; END $$");
    w.exec0("INSERT INTO stations (id, name) VALUES ('b', 'Station B')");
    w.exec0("INSERT INTO station_logins (login, station_id) VALUES ('station_b_login', 'b')");
    trainee = w.exec1("SELECT id FROM trainees")[0].as<long long>();
    w.commit();
  }
  pqxx::connection station(url("station_b_login"));
  {
    pqxx::work w(station);
    EXPECT_THROW(w.exec_params0(insertSessionSql(), kStationBSession, "a", trainee),
                 pqxx::insufficient_privilege);
  }
  {
    // Nor can it see the other station's session, nor add events to it.
    pqxx::work w(station);
    EXPECT_EQ(w.exec1("SELECT count(*) FROM sessions")[0].as<int>(), 0);
    EXPECT_THROW(w.exec_params0("INSERT INTO events (session_uuid, t_us, kind) VALUES ($1, 0, "
                                "'grasp')",
                                kStationASession),
                 pqxx::insufficient_privilege);
  }
  {
    // Nor samples.
    pqxx::work w(station);
    EXPECT_THROW(w.exec_params0(insertBlockSql(1), kStationASession), pqxx::insufficient_privilege);
  }
  {
    // Nor by a temporary table of its own named sessions, holding the other's uuid: the
    // checks read public.sessions.
    pqxx::work w(station);
    w.exec0("CREATE TEMP TABLE sessions (uuid UUID)");
    w.exec_params0("INSERT INTO sessions (uuid) VALUES ($1)", kStationASession);
    EXPECT_THROW(w.exec_params0(insertBlockSql(2), kStationASession), pqxx::insufficient_privilege);
  }
  {
    pqxx::work w(station);
    w.exec0("CREATE TEMP TABLE sessions (uuid UUID)");
    w.exec_params0("INSERT INTO sessions (uuid) VALUES ($1)", kStationASession);
    EXPECT_THROW(w.exec_params0("INSERT INTO events (session_uuid, t_us, kind) VALUES ($1, 0, "
                                "'grasp')",
                                kStationASession),
                 pqxx::insufficient_privilege);
  }
  {
    // Nor read any samples (its own included: reading is the instructors').
    pqxx::work w(station);
    EXPECT_THROW(w.exec1("SELECT count(*) FROM samples"), pqxx::insufficient_privilege);
  }
  {
    // Nor map itself to the other station.
    pqxx::work w(station);
    EXPECT_THROW(w.exec0("UPDATE station_logins SET station_id = 'a'"),
                 pqxx::insufficient_privilege);
  }
  // Its own session goes in, and it sees only that one.
  pqxx::work w(station);
  w.exec_params0(insertSessionSql(), kStationBSession, "b", trainee);
  w.exec_params0("INSERT INTO events (session_uuid, t_us, kind) VALUES ($1, 0, 'grasp')",
                 kStationBSession);
  const pqxx::result seen = w.exec("SELECT uuid FROM sessions");
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0][0].as<std::string>(), kStationBSession);
  w.commit();
}

TEST_F(CentreSchemaTest, HostileTraineeNamesRoundTripVerbatim) {
  CentreDb(url()).migrate();
  const std::vector<std::string> names = {
      "Robert'); DROP TABLE sessions;--",
      "O'Brien \"the\" \\ backslash; $1 $$ %s",
      "Zoë Ångström, 张伟, Дмитрий, 🩺",
      "  leading and trailing spaces  ",
      "tab\tnewline\nend",
  };
  pqxx::connection c(url());
  std::vector<long long> ids;
  {
    pqxx::work w(c);
    for (const std::string& name : names) {
      ids.push_back(w.exec_params1("INSERT INTO trainees (name) VALUES ($1) RETURNING id", name)[0]
                        .as<long long>());
    }
    w.commit();
  }
  pqxx::work w(c);
  for (std::size_t k = 0; k < names.size(); ++k) {
    EXPECT_EQ(
        w.exec_params1("SELECT name FROM trainees WHERE id = $1", ids[k])[0].as<std::string>(),
        names[k]);
    EXPECT_EQ(
        w.exec_params1("SELECT count(*) FROM trainees WHERE name = $1", names[k])[0].as<int>(), 1);
  }
  EXPECT_TRUE(w.exec1("SELECT to_regclass('sessions') IS NOT NULL")[0].as<bool>());
}

TEST_F(CentreSchemaTest, PasswordInUrlIsRefusedAndNeverShown) {
  try {
    CentreDb db("postgresql://palpa:s3cret@localhost:1/centre?sslmode=disable");
    FAIL() << "a URL with a password was accepted";
  } catch (const LoadError& e) {
    EXPECT_EQ(std::string(e.what()).find("s3cret"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("PGPASSWORD"), std::string::npos) << e.what();
    EXPECT_EQ(e.file(), "postgresql://palpa@localhost:1/centre?sslmode=disable");
  }
  EXPECT_THROW(CentreDb(url() + "&password=s3cret"), LoadError);
  EXPECT_EQ(redactedUrl("postgresql://u:p@h/db?password=x&sslmode=require"),
            "postgresql://u@h/db?sslmode=require");
  EXPECT_EQ(redactedUrl("postgresql:///db?host=/tmp&password=x"), "postgresql:///db?host=/tmp");
  EXPECT_EQ(redactedUrl("host=h password='a b\\'c' dbname=d"), "host=h dbname=d");
  EXPECT_EQ(redactedUrl("postgresql://h/db?mypassword=1"), "postgresql://h/db?mypassword=1");
}

TEST_F(CentreSchemaTest, StoppedServerIsALoadErrorNamingIt) {
  s_server->stop();
  try {
    CentreDb db(url());
    ADD_FAILURE() << "connected to a stopped server";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), url());
    EXPECT_NE(std::string(e.what()).find("cannot connect"), std::string::npos) << e.what();
  }
  s_server->start();
  CentreDb db(url());
  db.migrate();
  EXPECT_EQ(db.schemaVersion(), kCentreSchemaVersion);
}

}  // namespace
}  // namespace palpa::centre
