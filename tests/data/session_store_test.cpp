// The session database: migrations (from an empty file and from version 1, refusing a newer
// one), bit-exact sample round trips, events, metrics and scores, listings, hostile names
// stored verbatim, interrupted sessions of dead processes (and not of live ones), and failed
// writes that roll back.
#include "palpa/data/session_store.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <vector>

#include "../../data/src/schema.h"
#include "palpa/core/load_error.h"
#include "palpa/data/sample_fields.h"
#include "store_test_support.h"

namespace palpa::data {
namespace {

using test::RawDb;
using test::sampleAt;
using test::sessionStart;
using test::TempDir;

// Bit for bit, with two exceptions SQLite makes: NaN is stored as NULL (and read back as a
// quiet NaN), and a REAL column stores a whole number as an integer, so -0.0 reads back as
// +0.0 (equal under ==).
bool sameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b) ||
         (std::isnan(a) && std::isnan(b)) || (a == 0.0 && b == 0.0);
}

// Every field, doubles bit for bit.
void expectSameSample(const core::ServoSample& a, const core::ServoSample& b) {
  EXPECT_EQ(a.tick, b.tick);
  EXPECT_TRUE(sameBits(a.time_s, b.time_s)) << a.time_s << " vs " << b.time_s;
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(sameBits(a.position_mm[i], b.position_mm[i])) << "tick " << a.tick;
    EXPECT_TRUE(sameBits(a.force_mN[i], b.force_mN[i])) << "tick " << a.tick;
    EXPECT_TRUE(sameBits(a.torque_mNmm[i], b.torque_mNmm[i])) << "tick " << a.tick;
    EXPECT_TRUE(sameBits(a.simForce_mN[i], b.simForce_mN[i])) << "tick " << a.tick;
    EXPECT_TRUE(sameBits(a.simTorque_mNmm[i], b.simTorque_mNmm[i])) << "tick " << a.tick;
  }
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(sameBits(a.orientation[i], b.orientation[i])) << "tick " << a.tick;
  }
  EXPECT_EQ(a.buttons, b.buttons);
  EXPECT_EQ(a.tool, b.tool);
  EXPECT_EQ(a.toolEvents, b.toolEvents);
  EXPECT_EQ(a.safetyEvents, b.safetyEvents);
  EXPECT_EQ(std::bit_cast<std::uint32_t>(a.period_us), std::bit_cast<std::uint32_t>(b.period_us));
  EXPECT_EQ(std::bit_cast<std::uint32_t>(a.busy_us), std::bit_cast<std::uint32_t>(b.busy_us));
  EXPECT_EQ(a.graspId, b.graspId);
  EXPECT_TRUE(sameBits(a.maxStrain, b.maxStrain));
  EXPECT_EQ(a.cgIterations, b.cgIterations);
}

std::vector<core::ServoSample> samplesFrom(std::uint64_t first, std::uint64_t count) {
  std::vector<core::ServoSample> out;
  for (std::uint64_t k = first; k < first + count; ++k) out.push_back(sampleAt(k));
  return out;
}

bool hasColumn(RawDb& db, const std::string& table, const std::string& column) {
  return db.integer("SELECT count(*) FROM pragma_table_info('" + table + "') WHERE name = '" +
                    column + "'") == 1;
}

TEST(SessionStore, MigratesAnEmptyFileToTheCurrentSchema) {
  TempDir dir;
  const std::string path = dir.file("nested/folders/palpa.db");  // the folders do not exist yet
  {
    SessionStore store(path);
    EXPECT_EQ(store.path(), path);
    EXPECT_EQ(store.interruptedAtOpen(), 0);
    EXPECT_TRUE(store.sessions().empty());
  }
  RawDb db(path);
  EXPECT_EQ(db.integer("PRAGMA user_version"), SessionStore::schemaVersion());
  EXPECT_EQ(SessionStore::schemaVersion(), 6);
  EXPECT_EQ(db.text("PRAGMA journal_mode"), "wal");
  for (const char* table :
       {"trainees", "organs", "scenarios", "sessions", "samples", "events", "metrics"}) {
    EXPECT_EQ(db.integer(std::string("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND "
                                     "name = '") +
                         table + "'"),
              1)
        << table;
  }
  EXPECT_NE(db.text("SELECT sql FROM sqlite_master WHERE name = 'samples'").find("WITHOUT ROWID"),
            std::string::npos);
  EXPECT_TRUE(hasColumn(db, "sessions", "score"));
  EXPECT_TRUE(hasColumn(db, "sessions", "breakdown"));
  EXPECT_TRUE(hasColumn(db, "metrics", "unit"));
  EXPECT_TRUE(hasColumn(db, "samples", "fx_mN"));
  EXPECT_TRUE(hasColumn(db, "samples", "cg_iterations"));
  EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
}

// The samples table's columns, their order and their types, as a list: "name TYPE, ...".
std::string sampleColumnsOf(RawDb& db) {
  return db.text(
      "SELECT group_concat(name || ' ' || type, ', ') FROM (SELECT name, type FROM "
      "pragma_table_info('samples') WHERE name != 'session_id' ORDER BY cid)");
}

// The same from the one description (sample_fields.h), for the columns up to a version.
std::string describedColumns(int upToVersion) {
  std::string list;
  for (const SampleField& field : kSampleFields) {
    if (field.since > upToVersion) continue;
    if (!list.empty()) list += ", ";
    list += std::string(field.column) + (field.kind == SampleKind::Integer ? " INTEGER" : " REAL");
  }
  return list;
}

// Version 1's table is kept verbatim, so the description must say exactly what it holds; the
// later columns come from the description alone, in its order.
TEST(SessionStore, TheSamplesTableIsTheDescribedColumnsAtEveryVersion) {
  TempDir dir;
  {
    RawDb v1(dir.file("v1.db"));
    v1.exec(schemaV1Sql());
    EXPECT_EQ(sampleColumnsOf(v1), describedColumns(1));
  }
  { SessionStore store(dir.file("now.db")); }
  RawDb now(dir.file("now.db"));
  EXPECT_EQ(sampleColumnsOf(now), describedColumns(kSchemaVersion));
  EXPECT_NE(describedColumns(kSchemaVersion).find("cg_iterations INTEGER"), std::string::npos);
}

// Session 1 of trainee 1 on organ 1, completed, one sample counted, as an older build wrote it.
void insertCompletedSession(RawDb& db) {
  db.exec("INSERT INTO trainees (id, name, created) VALUES (1, 'Ada', '2025-01-02T03:04:05Z')");
  db.exec("INSERT INTO organs (id, name, parameters) VALUES (1, 'liver', '{}')");
  db.exec(
      "INSERT INTO sessions (id, trainee_id, organ_id, device, app_version, parameters, "
      "started, ended, status, sample_count) VALUES (1, 1, 1, 'touch', '0.1.0', '{}', "
      "'2025-01-02T03:04:06Z', '2025-01-02T03:05:06Z', 'completed', 1)");
}

// A file a version-2 build wrote gains the CG iterations column; its rows read back 0 there,
// and new rows store it.
TEST(SessionStore, MigratesAVersion2DatabaseAddingTheSampleColumns) {
  TempDir dir;
  const std::string path = dir.file("v2.db");
  {
    RawDb db(path);
    db.exec(schemaV1Sql());
    db.exec(schemaV2Sql());
    db.exec("PRAGMA user_version = 2");
    insertCompletedSession(db);
    db.exec(
        "INSERT INTO samples (session_id, tick, buttons, fx_mN, tool_state, tool_events, "
        "safety_events, grasp_id) VALUES (1, 41, 1, -123.5, 2, 0, 0, 7)");
    EXPECT_FALSE(hasColumn(db, "samples", "cg_iterations"));
  }
  SessionStore store(path);
  {
    RawDb db(path);
    EXPECT_EQ(db.integer("PRAGMA user_version"), kSchemaVersion);
    EXPECT_TRUE(hasColumn(db, "samples", "cg_iterations"));
    EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
  }
  const std::vector<core::ServoSample> before = store.samples(1);
  ASSERT_EQ(before.size(), 1u);
  EXPECT_EQ(before[0].tick, 41u);
  EXPECT_EQ(before[0].graspId, 7u);
  EXPECT_EQ(before[0].force_mN[0], -123.5);
  EXPECT_EQ(before[0].tool, core::ToolState::Grasping);
  EXPECT_EQ(before[0].cgIterations, 0u);
  core::ServoSample next = sampleAt(42);
  next.cgIterations = 63;
  store.appendSamples(1, std::span<const core::ServoSample>(&next, 1));
  const std::vector<core::ServoSample> after = store.samples(1);
  ASSERT_EQ(after.size(), 2u);
  EXPECT_EQ(after[1].cgIterations, 63u);
  EXPECT_EQ(store.session(1).samples, 2);
}

// Version 5 keys the samples by (session, tick, tool): a version-4 file's rows become the
// left hand's, and a two-handed session stores both hands' samples of a tick.
TEST(SessionStore, MigratesAVersion4DatabaseToSamplesKeyedByTool) {
  TempDir dir;
  const std::string path = dir.file("v4.db");
  {
    RawDb db(path);
    for (int version = 1; version <= 4; ++version) db.exec(migrationSql(version));
    db.exec("PRAGMA user_version = 4");
    insertCompletedSession(db);
    db.exec(
        "INSERT INTO samples (session_id, tick, buttons, fx_mN, tool_state, tool_events, "
        "safety_events, grasp_id, grip_mN) VALUES (1, 41, 1, -123.5, 2, 0, 0, 7, 250.0)");
    EXPECT_FALSE(hasColumn(db, "samples", "tool"));
  }
  SessionStore store(path);
  {
    RawDb db(path);
    EXPECT_EQ(db.integer("PRAGMA user_version"), SessionStore::schemaVersion());
    EXPECT_EQ(sampleColumnsOf(db), describedColumns(5));
    EXPECT_NE(db.text("SELECT sql FROM sqlite_master WHERE name = 'samples'")
                  .find("PRIMARY KEY (session_id, tick, tool)"),
              std::string::npos);
    EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
    EXPECT_EQ(db.text("PRAGMA foreign_key_check"), "");
  }
  const std::vector<core::ServoSample> before = store.samples(1);
  ASSERT_EQ(before.size(), 1u);
  EXPECT_EQ(before[0].hand, 0);
  EXPECT_EQ(before[0].force_mN[0], -123.5);
  EXPECT_EQ(before[0].grip_mN, 250.0);
  // Both hands at tick 42, the right's given first: read back in (tick, tool) order.
  core::ServoSample right = sampleAt(42), left = sampleAt(42);
  right.hand = 1;
  right.force_mN[0] = 9.0;
  const core::ServoSample pair[2] = {right, left};
  store.appendSamples(1, pair);
  const std::vector<core::ServoSample> after = store.samples(1);
  ASSERT_EQ(after.size(), 3u);
  EXPECT_EQ(after[1].tick, 42u);
  EXPECT_EQ(after[1].hand, 0);
  EXPECT_EQ(after[2].hand, 1);
  EXPECT_EQ(after[2].force_mN[0], 9.0);
}

// xxxxxxxx-xxxx-4xxx-Nxxx-xxxxxxxxxxxx in lower-case hex, N one of 8, 9, a, b. (No
// std::regex: GCC 12's libstdc++ regex trips -Wmaybe-uninitialized under ASan.)
bool isUuidV4(const std::string& s) {
  if (s.size() != 36) return false;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const char c = s[k];
    if (k == 8 || k == 13 || k == 18 || k == 23) {
      if (c != '-') return false;
    } else if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) {
      return false;
    }
  }
  return s[14] == '4' && (s[19] == '8' || s[19] == '9' || s[19] == 'a' || s[19] == 'b');
}

// Every session gets a global identity: a random UUID and the id of the station (the database)
// that recorded it, which a centre server tells sessions and stations apart by.
TEST(SessionStore, GivesEverySessionAUuidAndTheStationsId) {
  TempDir dir;
  SessionStore store(dir.file("station.db"));
  const std::string station = store.stationId();
  EXPECT_TRUE(isUuidV4(station)) << station;
  std::set<std::string> uuids;
  for (int k = 0; k < 50; ++k) {
    const SessionInfo info = store.session(store.beginSession(sessionStart("Ada")));
    EXPECT_TRUE(isUuidV4(info.uuid)) << info.uuid;
    EXPECT_EQ(info.station, station);
    uuids.insert(info.uuid);
  }
  EXPECT_EQ(uuids.size(), 50u);
  // Another station's database draws another id; reopening keeps this one's.
  EXPECT_NE(SessionStore(dir.file("other.db")).stationId(), station);
  EXPECT_EQ(SessionStore(dir.file("station.db")).stationId(), station);
}

// A version-5 file's sessions are given distinct UUIDs and the station's id, and a second
// uuid like another's is refused.
TEST(SessionStore, MigratesAVersion5DatabaseGivingItsSessionsUuids) {
  TempDir dir;
  const std::string path = dir.file("v5.db");
  {
    RawDb db(path);
    for (int version = 1; version <= 5; ++version) db.exec(migrationSql(version));
    db.exec("PRAGMA user_version = 5");
    insertCompletedSession(db);
    db.exec(
        "INSERT INTO sessions (id, trainee_id, organ_id, device, app_version, parameters, "
        "started, status) VALUES (2, 1, 1, 'touch', '0.1.0', '{}', '2025-01-03T00:00:00Z', "
        "'interrupted')");
    EXPECT_FALSE(hasColumn(db, "sessions", "uuid"));
  }
  SessionStore store(path);
  const std::vector<SessionInfo> sessions = store.sessions();
  ASSERT_EQ(sessions.size(), 2u);
  EXPECT_TRUE(isUuidV4(sessions[0].uuid)) << sessions[0].uuid;
  EXPECT_TRUE(isUuidV4(sessions[1].uuid)) << sessions[1].uuid;
  EXPECT_NE(sessions[0].uuid, sessions[1].uuid);
  EXPECT_EQ(sessions[0].station, store.stationId());
  EXPECT_EQ(sessions[1].station, store.stationId());
  RawDb db(path);
  EXPECT_EQ(db.integer("PRAGMA user_version"), 6);
  EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
  EXPECT_THROW(db.exec("UPDATE sessions SET uuid = (SELECT uuid FROM sessions WHERE id = 1) "
                       "WHERE id = 2"),
               std::runtime_error);
}

TEST(SessionStore, MigratesAVersion1DatabaseKeepingItsRows) {
  TempDir dir;
  const std::string path = dir.file("v1.db");
  {
    // What a version-1 build left: one completed session with samples and a metric, and one
    // still 'running' (version 1 recorded no owning process).
    RawDb db(path);
    db.exec(schemaV1Sql());
    db.exec("PRAGMA user_version = 1");
    db.exec("INSERT INTO trainees (id, name, created) VALUES (1, 'Ada', '2024-01-02T03:04:05Z')");
    db.exec("INSERT INTO organs (id, name, parameters) VALUES (1, 'liver', '{\"E_kPa\":5}')");
    db.exec(
        "INSERT INTO sessions (id, trainee_id, scenario_id, organ_id, device, app_version, "
        "parameters, started, ended, status) VALUES "
        "(1, 1, NULL, 1, 'touch', '0.0.9', '{}', '2024-01-02T03:04:06Z', "
        "'2024-01-02T03:05:06Z', 'completed'),"
        "(2, 1, NULL, 1, 'touch', '0.0.9', '{}', '2024-01-02T04:00:00Z', NULL, 'running')");
    for (int tick = 0; tick < 3; ++tick) {
      db.exec("INSERT INTO samples VALUES (1, " + std::to_string(tick) +
              ", 0.001, 1.5, 2.5, 3.5, 1, 0, 0, 0, 0, 10, 20, 30, 0, 0, 0, 10, 20, 30, 0, 0, 0, "
              "2, 0, 0, 0.01, 1000, 50, 1)");
    }
    db.exec("INSERT INTO metrics (session_id, name, value) VALUES (1, 'duration', 60.0)");
  }
  SessionStore store(path);
  EXPECT_EQ(store.interruptedAtOpen(), 1);  // the ownerless 'running' one
  {
    RawDb db(path);
    EXPECT_EQ(db.integer("PRAGMA user_version"), SessionStore::schemaVersion());
    EXPECT_TRUE(hasColumn(db, "sessions", "score"));
    EXPECT_TRUE(hasColumn(db, "metrics", "unit"));
  }
  const std::vector<SessionInfo> sessions = store.sessions();
  ASSERT_EQ(sessions.size(), 2u);
  EXPECT_EQ(sessions[0].trainee, "Ada");
  EXPECT_EQ(sessions[0].organ, "liver");
  EXPECT_EQ(sessions[0].organJson, "{\"E_kPa\":5}");
  EXPECT_EQ(sessions[0].status, "completed");
  EXPECT_EQ(sessions[0].ended, "2024-01-02T03:05:06Z");
  EXPECT_EQ(sessions[0].samples, 3);  // counted by the migration
  EXPECT_FALSE(sessions[0].score.has_value());
  EXPECT_EQ(sessions[1].status, "interrupted");
  const std::vector<core::ServoSample> samples = store.samples(1);
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_EQ(samples[2].tick, 2u);
  EXPECT_EQ(samples[2].position_mm[1], 2.5);
  EXPECT_EQ(samples[2].force_mN[2], 30.0);
  EXPECT_EQ(samples[2].tool, core::ToolState::Grasping);
  const std::vector<Metric> metrics = store.metrics(1);
  ASSERT_EQ(metrics.size(), 1u);
  EXPECT_EQ(metrics[0].name, "duration");
  EXPECT_EQ(metrics[0].value, 60.0);
  EXPECT_EQ(metrics[0].unit, "");
  // The new columns work on the migrated rows.
  const Metric duration{"duration", 60.0, "s"};
  store.writeScore(1, std::span<const Metric>(&duration, 1), 71.5, R"({"duration":1.0})");
  EXPECT_EQ(store.session(1).score, 71.5);
  EXPECT_EQ(store.metrics(1)[0].unit, "s");
}

TEST(SessionStore, RefusesADatabaseFromANewerBuild) {
  TempDir dir;
  const std::string path = dir.file("future.db");
  const int future = SessionStore::schemaVersion() + 1;
  {
    RawDb db(path);
    db.exec("CREATE TABLE from_the_future (x INTEGER)");
    db.exec("PRAGMA user_version = " + std::to_string(future));
  }
  try {
    SessionStore store(path);
    FAIL() << "opened a database of schema version " << future;
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos) << e.what();
  }
  RawDb db(path);
  EXPECT_EQ(db.integer("PRAGMA user_version"), future);  // left as it was
}

TEST(SessionStore, SamplesRoundTripBitExactInTickOrder) {
  TempDir dir;
  SessionStore store(dir.file("s.db"));
  const std::int64_t session = store.beginSession(sessionStart("Ada"));
  std::vector<core::ServoSample> late = samplesFrom(600, 400);
  std::vector<core::ServoSample> early = samplesFrom(0, 600);
  // Values a real recording can hold: a bad pose (NaN), an infinite simulated force, extremes.
  early[7].position_mm[0] = std::numeric_limits<double>::quiet_NaN();
  early[7].safetyEvents = core::kBadPose;
  early[8].simForce_mN[1] = std::numeric_limits<double>::infinity();
  early[9].force_mN[2] = std::numeric_limits<double>::max();
  early[9].torque_mNmm[0] = -std::numeric_limits<double>::denorm_min();
  early[10].graspId = std::numeric_limits<std::uint64_t>::max();
  early[10].toolEvents = 0xffffffffu;
  early[11].force_mN[0] = -0.0;        // a force ramped in from zero
  store.appendSamples(session, late);  // out of order on purpose
  store.appendSamples(session, early);
  const std::vector<core::ServoSample> back = store.samples(session);
  ASSERT_EQ(back.size(), 1000u);
  for (std::size_t k = 0; k < back.size(); ++k) {
    const core::ServoSample& expected = k < 600 ? early[k] : late[k - 600];
    ASSERT_EQ(back[k].tick, k);
    expectSameSample(back[k], expected);
  }
  EXPECT_TRUE(std::isnan(back[7].position_mm[0]));
  EXPECT_EQ(back[9].force_mN[2], std::numeric_limits<double>::max());
  EXPECT_EQ(back[11].force_mN[0], 0.0);
  EXPECT_EQ(store.session(session).samples, 1000);
}

TEST(SessionStore, GivesASessionsSamplesInPiecesInTickOrder) {
  TempDir dir;
  SessionStore store(dir.file("s.db"));
  const std::int64_t session = store.beginSession(sessionStart("Ada"));
  const std::int64_t other = store.beginSession(sessionStart("Grace"));
  store.appendSamples(session, samplesFrom(1000, 1500));  // out of order on purpose
  store.appendSamples(session, samplesFrom(0, 1000));
  store.appendSamples(other, samplesFrom(0, 10));
  std::vector<std::size_t> sizes;
  std::vector<core::ServoSample> gathered;
  const std::uint64_t given =
      store.forEachSamplePiece(session, 1000, [&](std::span<const core::ServoSample> piece) {
        sizes.push_back(piece.size());
        gathered.insert(gathered.end(), piece.begin(), piece.end());
      });
  EXPECT_EQ(given, 2500u);
  EXPECT_EQ(sizes, (std::vector<std::size_t>{1000, 1000, 500}));
  const std::vector<core::ServoSample> whole = store.samples(session);
  ASSERT_EQ(gathered.size(), whole.size());
  for (std::size_t k = 0; k < whole.size(); ++k) {
    ASSERT_EQ(gathered[k].tick, k);
    expectSameSample(gathered[k], whole[k]);
  }
  // A session without samples gives no piece.
  const std::int64_t empty = store.beginSession(sessionStart("Ada"));
  int pieces = 0;
  EXPECT_EQ(store.forEachSamplePiece(empty, 1000, [&](auto) { ++pieces; }), 0u);
  EXPECT_EQ(pieces, 0);
}

TEST(SessionStore, EventsMetricsScoreAndBreakdownRoundTrip) {
  TempDir dir;
  SessionStore store(dir.file("s.db"));
  const std::int64_t session = store.beginSession(sessionStart("Ada"));
  EXPECT_EQ(store.breakdown(session), "");
  EXPECT_FALSE(store.session(session).score.has_value());
  const std::vector<SessionEvent> events = {{1500000, "grasp_start", "grasp 1"},
                                            {2750000, "force_limit", "simulated 4.2 N"},
                                            {2000000, "grasp_end", "grasp 1"}};
  store.addEvents(session, events);
  const std::vector<SessionEvent> back = store.events(session);
  ASSERT_EQ(back.size(), 3u);  // in time order
  EXPECT_EQ(back[0].t_us, 1500000);
  EXPECT_EQ(back[0].kind, "grasp_start");
  EXPECT_EQ(back[0].detail, "grasp 1");
  EXPECT_EQ(back[1].kind, "grasp_end");
  EXPECT_EQ(back[2].t_us, 2750000);
  EXPECT_EQ(back[2].detail, "simulated 4.2 N");

  const std::vector<Metric> first = {{"peak_force", 3.25, "N"}, {"duration", 42.125, "s"}};
  store.writeScore(session, first, 55.0, R"({"peak_force":0.4})");
  // Scoring again replaces the metrics, score and breakdown.
  const std::vector<Metric> second = {
      {"duration", 41.0, "s"}, {"jerk", 1.0 / 3.0, "mm/s^3"}, {"impulse", 0.1 + 0.2, "N*s"}};
  store.writeScore(session, second, 87.5, R"({"duration":0.9,"jerk":0.8})");
  const std::vector<Metric> metrics = store.metrics(session);
  ASSERT_EQ(metrics.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(metrics[k].name, second[k].name);
    EXPECT_EQ(metrics[k].value, second[k].value);
    EXPECT_EQ(metrics[k].unit, second[k].unit);
  }
  EXPECT_EQ(store.session(session).score, 87.5);
  EXPECT_EQ(store.breakdown(session), R"({"duration":0.9,"jerk":0.8})");
  EXPECT_THROW(store.writeScore(session, second, 100.5, "{}"), LoadError);
  EXPECT_EQ(store.session(session).score, 87.5);

  store.endSession(session, "completed");
  const SessionInfo info = store.session(session);
  EXPECT_EQ(info.status, "completed");
  EXPECT_FALSE(info.ended.empty());
  EXPECT_THROW(store.endSession(session, "exploded"), LoadError);  // not a status
  EXPECT_EQ(store.session(session).status, "completed");
}

TEST(SessionStore, ListsTraineesAndSessionsWithCounts) {
  TempDir dir;
  SessionStore store(dir.file("s.db"));
  const std::int64_t a1 = store.beginSession(sessionStart("Ada"));
  SessionStart other = sessionStart("Grace");
  other.scenario.clear();
  other.organJson = R"({"young_modulus_kPa":9.0,"lattice_mm":4.0})";
  const std::int64_t g1 = store.beginSession(other);
  const std::int64_t a2 = store.beginSession(sessionStart("Ada"));
  store.appendSamples(a1, samplesFrom(0, 120));
  store.appendSamples(a2, samplesFrom(0, 30));
  store.appendSamples(a2, samplesFrom(30, 5));
  store.endSession(a1, "completed");
  EXPECT_EQ(store.trainee("Ada"), store.trainee("Ada"));
  store.trainee("Linus");  // no sessions yet

  const std::vector<TraineeInfo> trainees = store.trainees();
  ASSERT_EQ(trainees.size(), 3u);  // by name
  EXPECT_EQ(trainees[0].name, "Ada");
  EXPECT_EQ(trainees[0].sessions, 2);
  EXPECT_EQ(trainees[1].name, "Grace");
  EXPECT_EQ(trainees[1].sessions, 1);
  EXPECT_EQ(trainees[2].name, "Linus");
  EXPECT_EQ(trainees[2].sessions, 0);
  EXPECT_FALSE(trainees[0].created.empty());

  const std::vector<SessionInfo> all = store.sessions();
  ASSERT_EQ(all.size(), 3u);  // by start time
  EXPECT_EQ(all[0].id, a1);
  EXPECT_EQ(all[1].id, g1);
  EXPECT_EQ(all[2].id, a2);
  EXPECT_EQ(all[0].samples, 120);
  EXPECT_EQ(all[1].samples, 0);
  EXPECT_EQ(all[2].samples, 35);
  EXPECT_EQ(all[0].status, "completed");
  EXPECT_EQ(all[2].status, "running");
  EXPECT_TRUE(all[2].ended.empty());
  EXPECT_EQ(all[0].scenario, "lift the lobe");
  EXPECT_EQ(all[0].scenarioJson, sessionStart("Ada").scenarioJson);
  EXPECT_EQ(all[1].scenario, "");
  EXPECT_EQ(all[1].organJson, other.organJson);
  EXPECT_EQ(all[0].device, "scripted: PHANToM Premium 1.5 6-DOF");
  EXPECT_EQ(all[0].appVersion, "0.1.0");
  EXPECT_EQ(all[0].parametersJson, R"({"script":"lift.txt"})");
  EXPECT_LE(all[0].started, all[2].started);

  const std::vector<SessionInfo> ada = store.sessions("Ada");
  ASSERT_EQ(ada.size(), 2u);
  EXPECT_EQ(ada[0].id, a1);
  EXPECT_EQ(ada[1].id, a2);
  EXPECT_TRUE(store.sessions("Nobody").empty());

  // Snapshots: the same organ JSON reuses its row, a changed one is a new row.
  RawDb db(store.path());
  EXPECT_EQ(db.integer("SELECT count(*) FROM organs"), 2);
  EXPECT_EQ(db.integer("SELECT count(*) FROM scenarios"), 1);
  EXPECT_EQ(db.integer("SELECT count(DISTINCT organ_id) FROM sessions"), 2);
}

TEST(SessionStore, AMissingSessionThrowsNamingTheFile) {
  TempDir dir;
  SessionStore store(dir.file("s.db"));
  try {
    store.session(999);
    FAIL() << "found session 999";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), store.path());
    EXPECT_NE(std::string(e.what()).find("999"), std::string::npos) << e.what();
  }
  EXPECT_THROW(store.endSession(999, "completed"), LoadError);
  EXPECT_THROW(store.breakdown(999), LoadError);
  EXPECT_THROW(store.writeScore(999, {}, 50.0, "{}"), LoadError);
  // Foreign keys are on: samples of no session are refused.
  const std::vector<core::ServoSample> samples = samplesFrom(0, 3);
  EXPECT_THROW(store.appendSamples(999, samples), LoadError);
  EXPECT_TRUE(store.samples(999).empty());
}

TEST(SessionStore, StoresHostileTextVerbatim) {
  TempDir dir;
  SessionStore store(dir.file("s.db"));
  const std::string bobby = "Robert'); DROP TABLE sessions;--";
  SessionStart start = sessionStart(bobby);
  start.organ = "liver\"; DELETE FROM organs; --";
  start.device = "it's a \"device\" \xc3\xa9\xe2\x9c\x93";  // quotes and UTF-8
  const std::int64_t session = store.beginSession(start);
  const SessionEvent odd{5, "error", "'); DROP TABLE samples;--"};
  store.addEvents(session, std::span<const SessionEvent>(&odd, 1));
  const std::vector<TraineeInfo> trainees = store.trainees();
  ASSERT_EQ(trainees.size(), 1u);
  EXPECT_EQ(trainees[0].name, bobby);
  const SessionInfo info = store.session(session);
  EXPECT_EQ(info.trainee, bobby);
  EXPECT_EQ(info.organ, start.organ);
  EXPECT_EQ(info.device, start.device);
  EXPECT_EQ(store.sessions(bobby).size(), 1u);
  EXPECT_EQ(store.events(session).at(0).detail, odd.detail);
  RawDb db(store.path());
  for (const char* table : {"sessions", "organs", "samples"}) {
    EXPECT_EQ(
        db.integer(std::string("SELECT count(*) FROM sqlite_master WHERE name = '") + table + "'"),
        1);
  }
}

TEST(SessionStore, MarksASessionOfADeadProcessInterruptedAndKeepsItsSamples) {
  TempDir dir;
  const std::string path = dir.file("s.db");
  {
    SessionStore schema(path);  // closed again: no connection may cross the fork
  }
  // The child records like the app and dies without ending the session, as a kill -9 would.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int code = 1;
    try {
      SessionStore store(path);
      const std::int64_t session = store.beginSession(sessionStart("Ada"));
      store.appendSamples(session, samplesFrom(0, 250));
      code = session == 1 ? 0 : 2;
    } catch (...) {
      code = 3;
    }
    _exit(code);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);  // reaped: the pid no longer names a process
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);

  {
    SessionStore store(path);
    EXPECT_EQ(store.interruptedAtOpen(), 1);
    const SessionInfo info = store.session(1);
    EXPECT_EQ(info.status, "interrupted");
    EXPECT_FALSE(info.ended.empty());
    EXPECT_EQ(info.samples, 250);
    const std::vector<core::ServoSample> samples = store.samples(1);
    ASSERT_EQ(samples.size(), 250u);
    for (std::size_t k = 0; k < samples.size(); ++k) expectSameSample(samples[k], sampleAt(k));
  }
  SessionStore again(path);
  EXPECT_EQ(again.interruptedAtOpen(), 0);  // once only
  EXPECT_EQ(again.session(1).status, "interrupted");
}

TEST(SessionStore, LeavesALiveSessionOfThisProcessRunning) {
  TempDir dir;
  const std::string path = dir.file("s.db");
  SessionStore recording(path);
  const std::int64_t session = recording.beginSession(sessionStart("Ada"));
  recording.appendSamples(session, samplesFrom(0, 10));
  SessionStore second(path);  // e.g. the recorder's own connection, or `palpa sessions`
  EXPECT_EQ(second.interruptedAtOpen(), 0);
  EXPECT_EQ(second.session(session).status, "running");
  recording.appendSamples(session, samplesFrom(10, 10));
  recording.endSession(session, "completed");
  EXPECT_EQ(second.session(session).status, "completed");
  EXPECT_EQ(second.session(session).samples, 20);
}

TEST(SessionStore, MarksASessionWhosePidWasReusedOrWhoseMachineRebooted) {
  TempDir dir;
  const std::string path = dir.file("s.db");
  std::int64_t reused = 0;
  std::int64_t rebooted = 0;
  std::int64_t live = 0;
  {
    SessionStore store(path);
    reused = store.beginSession(sessionStart("Ada"));
    rebooted = store.beginSession(sessionStart("Ada"));
    live = store.beginSession(sessionStart("Ada"));
  }
  {
    // Same pid as this process, but another start time: the pid now names another process.
    RawDb db(path);
    db.exec("UPDATE sessions SET owner_start = owner_start + 1 WHERE id = " +
            std::to_string(reused));
    db.exec("UPDATE sessions SET owner_boot = 'another-boot' WHERE id = " +
            std::to_string(rebooted));
  }
  SessionStore store(path);
  EXPECT_EQ(store.interruptedAtOpen(), 2);
  EXPECT_EQ(store.session(reused).status, "interrupted");
  EXPECT_EQ(store.session(rebooted).status, "interrupted");
  EXPECT_EQ(store.session(live).status, "running");
}

TEST(SessionStore, AFailedAppendRollsBackAndNamesTheFile) {
  TempDir dir;
  SessionStore store(dir.file("s.db"));
  const std::int64_t session = store.beginSession(sessionStart("Ada"));
  store.appendSamples(session, samplesFrom(0, 100));
  // Tick 150 twice: the batch fails at its end, and none of it may remain.
  std::vector<core::ServoSample> batch = samplesFrom(100, 100);
  batch.push_back(sampleAt(150));
  try {
    store.appendSamples(session, batch);
    FAIL() << "a duplicate tick was accepted";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), store.path());
    EXPECT_NE(std::string(e.what()).find("UNIQUE"), std::string::npos) << e.what();
  }
  EXPECT_EQ(store.samples(session).size(), 100u);
  EXPECT_EQ(store.session(session).samples, 100);
  store.appendSamples(session, samplesFrom(100, 100));  // the connection is still usable
  EXPECT_EQ(store.samples(session).size(), 200u);
}

TEST(SessionStore, AFullDiskFailsTheAppendAndKeepsWhatWasWritten) {
  TempDir dir;
  SessionStore store(dir.file("s.db"));
  const std::int64_t session = store.beginSession(sessionStart("Ada"));
  store.appendSamples(session, samplesFrom(0, 500));
  store.restrictForTests(1, false);  // no page beyond the current ones
  try {
    store.appendSamples(session, samplesFrom(500, 5000));
    FAIL() << "5000 samples fitted in no new page";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), store.path());
    EXPECT_NE(std::string(e.what()).find("full"), std::string::npos) << e.what();
  }
  EXPECT_EQ(store.samples(session).size(), 500u);
  EXPECT_EQ(store.session(session).samples, 500);
  RawDb db(store.path());
  EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
  store.restrictForTests(0, false);
  store.appendSamples(session, samplesFrom(500, 5000));
  EXPECT_EQ(db.integer("SELECT count(*) FROM samples"), 5500);
}

TEST(SessionStore, AReadOnlyConnectionFailsWritesAndStillReads) {
  TempDir dir;
  SessionStore store(dir.file("s.db"));
  const std::int64_t session = store.beginSession(sessionStart("Ada"));
  store.appendSamples(session, samplesFrom(0, 10));
  store.restrictForTests(0, true);
  try {
    store.appendSamples(session, samplesFrom(10, 10));
    FAIL() << "wrote through a read-only connection";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("readonly"), std::string::npos) << e.what();
  }
  EXPECT_THROW(store.beginSession(sessionStart("Grace")), LoadError);
  EXPECT_EQ(store.samples(session).size(), 10u);
  EXPECT_EQ(store.trainees().size(), 1u);
}

TEST(SessionStore, DefaultPathFollowsXdgDataHomeThenHome) {
  const char* savedXdg = std::getenv("XDG_DATA_HOME");
  const char* savedHome = std::getenv("HOME");
  const std::string xdg = savedXdg != nullptr ? savedXdg : "";
  const std::string home = savedHome != nullptr ? savedHome : "";
  setenv("XDG_DATA_HOME", "/srv/data", 1);
  EXPECT_EQ(SessionStore::defaultPath(), "/srv/data/palpa/palpa.db");
  unsetenv("XDG_DATA_HOME");
  setenv("HOME", "/home/ada", 1);
  EXPECT_EQ(SessionStore::defaultPath(), "/home/ada/.local/share/palpa/palpa.db");
  setenv("XDG_DATA_HOME", "relative/ignored", 1);  // the XDG spec: only absolute paths count
  EXPECT_EQ(SessionStore::defaultPath(), "/home/ada/.local/share/palpa/palpa.db");
  if (savedXdg != nullptr) {
    setenv("XDG_DATA_HOME", xdg.c_str(), 1);
  } else {
    unsetenv("XDG_DATA_HOME");
  }
  if (savedHome != nullptr) {
    setenv("HOME", home.c_str(), 1);
  } else {
    unsetenv("HOME");
  }
}

TEST(SessionStore, AFileThatIsNotADatabaseFailsNamingIt) {
  TempDir dir;
  const std::string path = dir.file("notes.db");
  {
    std::FILE* file = std::fopen(path.c_str(), "w");
    ASSERT_NE(file, nullptr);
    std::fputs("these are my notes, not a database; they go on for a while to fill a header...\n",
               file);
    std::fclose(file);
  }
  try {
    SessionStore store(path);
    FAIL() << "opened a text file as a database";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), path);
  }
}

}  // namespace
}  // namespace palpa::data
