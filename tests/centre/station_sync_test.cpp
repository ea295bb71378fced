// palpa sync against a real PostgreSQL server: every finished session sent once with its
// samples bit for bit, nothing the second time; a sync killed (kill -9) in the middle of a
// session's COPY leaves nothing of it and the rerun sends it whole; a stopped server is an
// error naming it, and the rerun after it comes back completes.
#include "palpa/centre/station_sync.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <pqxx/pqxx>
#include <string>
#include <thread>
#include <vector>

#include "../data/store_test_support.h"
#include "palpa/centre/centre_schema.h"
#include "palpa/centre/centre_source.h"
#include "palpa/centre/session_upload.h"
#include "palpa/core/load_error.h"
#include "palpa/data/sample_fields.h"
#include "postgres_server.h"

namespace palpa::centre {
namespace {

using data::SessionInfo;
using data::SessionStore;
using data::test::sampleAt;
using data::test::sessionStart;
using data::test::TempDir;
using test::PostgresServer;

class StationSyncTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { s_server = std::make_unique<PostgresServer>(); }
  static void TearDownTestSuite() { s_server.reset(); }

  void SetUp() override {
    ASSERT_NE(s_server, nullptr);
    if (!s_server->running()) s_server->start();
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    m_database = "s_";
    for (char c : std::string(info->name())) m_database += static_cast<char>(std::tolower(c));
    {
      pqxx::connection admin(s_server->url());
      pqxx::nontransaction n(admin);
      n.exec0("DROP DATABASE IF EXISTS " + m_database);
      n.exec0("CREATE DATABASE " + m_database);
    }
    CentreDb(url()).migrate();
  }

  std::string url() const { return s_server->url(m_database); }

  // A finished session of `trainee` with `samples` samples, two events, a metric and a score.
  static std::int64_t recordSession(SessionStore& store, const std::string& trainee,
                                    std::uint64_t samples, const std::string& status) {
    const std::int64_t id = store.beginSession(sessionStart(trainee));
    std::vector<core::ServoSample> batch;
    for (std::uint64_t k = 0; k < samples; ++k) {
      batch.push_back(sampleAt(k));
      if (batch.size() == 10000 || k + 1 == samples) {
        store.appendSamples(id, batch);
        batch.clear();
      }
    }
    const data::SessionEvent events[] = {{1000, "grasp_start", "grasp 1 at (0, 0, 45) mm"},
                                         {2000, "slip", "tab\there, newline\nthere, back\\slash"}};
    store.addEvents(id, events);
    const data::Metric metrics[] = {{"peak_force_N", 1.2345678901234567, "N"}};
    store.writeScore(id, metrics, 87.65432109876543, R"({"items":[]})");
    store.endSession(id, status);
    return id;
  }

  // A login role in `group`, made once for the cluster (whichever test runs first).
  void addLogin(const std::string& login, const std::string& group) {
    pqxx::connection owner(url());
    pqxx::work w(owner);
    w.exec0("DO $$ BEGIN IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = '" + login +
            "') THEN CREATE ROLE " + login + " LOGIN IN ROLE " + group + "; END IF; END $$");
    w.commit();
  }

  // The error syncing `store` as `login` fails with, or "" (a test failure) if it sends.
  std::string syncRefusal(const SessionStore& store, const std::string& login) {
    try {
      SessionUploader server(s_server->url(m_database, login));
      syncStation(store, server);
      ADD_FAILURE() << login << " synced";
      return {};
    } catch (const LoadError& e) {
      return e.what();
    }
  }

  std::int64_t count(const std::string& sql) {
    pqxx::connection c(url());
    pqxx::nontransaction n(c);
    return n.exec1(sql)[0].as<std::int64_t>();
  }

  static std::unique_ptr<PostgresServer> s_server;
  std::string m_database;
};

std::unique_ptr<PostgresServer> StationSyncTest::s_server;

TEST_F(StationSyncTest, SendsEveryFinishedSessionOnceWithItsSamplesBitForBit) {
  TempDir dir;
  SessionStore store(dir.file("station.db"));
  const std::string hostile = "O'Brien\"); DROP TABLE sessions;-- \xc3\xa9\xe2\x9c\x93";
  recordSession(store, "Ada", 3000, "completed");
  const std::int64_t second = recordSession(store, hostile, 1500, "interrupted");
  store.beginSession(sessionStart("Grace"));  // still running: not sent
  SessionUploader server(url());
  const SyncReport first = syncStation(store, server);
  EXPECT_EQ(first.sent, 2);
  EXPECT_EQ(first.alreadyThere, 0);
  EXPECT_EQ(first.stillRunning, 1);
  EXPECT_EQ(first.samples, 4500u);
  const SyncReport again = syncStation(store, server);
  EXPECT_EQ(again.sent, 0);
  EXPECT_EQ(again.alreadyThere, 2);
  EXPECT_EQ(again.samples, 0u);

  EXPECT_EQ(count("SELECT count(*) FROM sessions"), 2);
  EXPECT_EQ(count("SELECT count(*) FROM samples"), 4500);
  EXPECT_EQ(count("SELECT count(*) FROM events"), 4);
  const SessionInfo local = store.session(second);
  pqxx::connection c(url());
  pqxx::nontransaction n(c);
  const pqxx::row row = n.exec_params1(
      "SELECT t.name, s.station_id, s.status, s.sample_count, s.score, s.organ_name, "
      "s.scenario_name FROM sessions s JOIN trainees t ON t.id = s.trainee_id WHERE s.uuid = $1",
      local.uuid);
  EXPECT_EQ(row[0].as<std::string>(), hostile);
  EXPECT_EQ(row[1].as<std::string>(), store.stationId());
  EXPECT_EQ(row[2].as<std::string>(), "interrupted");
  EXPECT_EQ(row[3].as<std::int64_t>(), 1500);
  EXPECT_EQ(row[4].as<double>(), 87.65432109876543);
  EXPECT_EQ(row[5].as<std::string>(), "liver");
  EXPECT_EQ(row[6].as<std::string>(), "lift the lobe");
  EXPECT_EQ(n.exec_params1("SELECT detail FROM events WHERE session_uuid = $1 AND kind = 'slip'",
                           local.uuid)[0]
                .as<std::string>(),
            "tab\there, newline\nthere, back\\slash");
  // Every column of every sample, compared bit for bit with what the station recorded.
  const std::vector<core::ServoSample> recorded = store.samples(second);
  const pqxx::result rows =
      n.exec_params("SELECT " + data::sampleColumnList() +
                        " FROM samples WHERE session_uuid = $1 ORDER BY tick, tool",
                    local.uuid);
  ASSERT_EQ(rows.size(), recorded.size());
  int mismatches = 0;
  for (std::size_t k = 0; k < recorded.size(); ++k) {
    data::visitSample(recorded[k], [&](int column, auto value) {
      const pqxx::field f = rows[k][column];
      if constexpr (std::is_same_v<decltype(value), double>) {
        const double stored = f.is_null() ? std::nan("") : f.as<double>();
        const bool same =
            std::isnan(value) ? f.is_null() : std::memcmp(&value, &stored, sizeof value) == 0;
        mismatches += same ? 0 : 1;
      } else {
        mismatches += f.as<std::int64_t>() == value ? 0 : 1;
      }
    });
  }
  EXPECT_EQ(mismatches, 0);
}

// What a station sent reads back from the centre as the station reads it: the same listing,
// times, snapshots and samples bit for bit; found by uuid; rescored in place.
TEST_F(StationSyncTest, TheCentreReadsBackWhatAStationSent) {
  TempDir dir;
  SessionStore store(dir.file("station.db"));
  const std::int64_t id = recordSession(store, "Ada", 2000, "completed");
  SessionUploader uploader(url());
  syncStation(store, uploader);
  const CentreSource centre(url());
  const std::vector<SessionInfo> listed = centre.sessions();
  ASSERT_EQ(listed.size(), 1u);
  const SessionInfo local = store.session(id), remote = listed[0];
  EXPECT_EQ(remote.uuid, local.uuid);
  EXPECT_EQ(remote.station, local.station);
  EXPECT_EQ(remote.trainee, local.trainee);
  EXPECT_EQ(remote.scenario, local.scenario);
  EXPECT_EQ(remote.organ, local.organ);
  EXPECT_EQ(remote.started, local.started);
  EXPECT_EQ(remote.ended, local.ended);
  EXPECT_EQ(remote.status, local.status);
  EXPECT_EQ(remote.samples, local.samples);
  EXPECT_EQ(remote.score, local.score);
  EXPECT_EQ(nlohmann::json::parse(remote.scenarioJson), nlohmann::json::parse(local.scenarioJson));
  EXPECT_EQ(nlohmann::json::parse(remote.organJson), nlohmann::json::parse(local.organJson));
  EXPECT_EQ(centre.findSession(local.uuid), remote.id);
  EXPECT_EQ(centre.findSession(std::to_string(remote.id)), remote.id);
  EXPECT_THROW(centre.findSession("00000000-0000-4000-8000-000000000000"), LoadError);
  EXPECT_THROW(centre.findSession("not-a-uuid"), LoadError);
  ASSERT_EQ(centre.trainees().size(), 1u);
  EXPECT_EQ(centre.trainees()[0].sessions, 1);

  const std::vector<core::ServoSample> mine = store.samples(id), theirs = centre.samples(remote.id);
  ASSERT_EQ(theirs.size(), mine.size());
  int differing = 0;
  for (std::size_t k = 0; k < mine.size(); ++k) {
    data::visitSample(mine[k], [&](int column, auto value) {
      data::visitSample(theirs[k], [&](int other, auto remoteValue) {
        if (other != column) return;
        if constexpr (std::is_same_v<decltype(value), decltype(remoteValue)>) {
          differing += std::memcmp(&value, &remoteValue, sizeof value) == 0 ? 0 : 1;
        }
      });
    });
  }
  EXPECT_EQ(differing, 0);
  ASSERT_EQ(centre.events(remote.id).size(), 2u);
  EXPECT_EQ(centre.events(remote.id)[1].detail, "tab\there, newline\nthere, back\\slash");
  EXPECT_EQ(centre.metrics(remote.id)[0].value, 1.2345678901234567);

  CentreSource writer(url());
  const data::Metric rescored[] = {{"peak_force_N", 2.5, "N"}, {"path_length_mm", 12.25, "mm"}};
  writer.writeScore(remote.id, rescored, 42.125, R"({"items":[1]})");
  EXPECT_EQ(*centre.session(remote.id).score, 42.125);
  EXPECT_EQ(centre.metrics(remote.id).size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(centre.breakdown(remote.id)),
            nlohmann::json::parse(R"({"items":[1]})"));
}

// A station's own login (row-level security on, as in a centre) sends its sessions whole, by
// COPY, and cannot send another station's: its rows for them are refused.
TEST_F(StationSyncTest, AStationsLoginSendsItsOwnSessionsAndNoOtherStations) {
  TempDir dir;
  SessionStore mine(dir.file("mine.db")), theirs(dir.file("theirs.db"));
  recordSession(mine, "Ada", 5000, "completed");
  recordSession(theirs, "Grace", 10, "completed");
  addLogin("station_login", "palpa_station");
  {
    pqxx::connection owner(url());
    pqxx::work w(owner);
    w.exec_params0("INSERT INTO stations (id) VALUES ($1)", mine.stationId());
    w.exec_params0("INSERT INTO station_logins (login, station_id) VALUES ('station_login', $1)",
                   mine.stationId());
    w.commit();
  }
  SessionUploader station(s_server->url(m_database, "station_login"));
  const SyncReport sent = syncStation(mine, station);
  EXPECT_EQ(sent.sent, 1);
  EXPECT_EQ(sent.samples, 5000u);
  EXPECT_EQ(syncStation(mine, station).alreadyThere, 1);
  EXPECT_NE(syncRefusal(theirs, "station_login")
                .find("login station_login uploads as station " + mine.stationId() +
                      ", and this database is station " + theirs.stationId() + "'s"),
            std::string::npos);
  EXPECT_EQ(count("SELECT count(*) FROM sessions"), 1);
  EXPECT_EQ(count("SELECT count(*) FROM samples"), 5000);
  // A station's login mapped to no station is told how to register it, before anything is sent.
  addLogin("unmapped_login", "palpa_station");
  const std::string unmapped = syncRefusal(theirs, "unmapped_login");
  EXPECT_NE(unmapped.find("login unmapped_login uploads as no station"), std::string::npos)
      << unmapped;
  EXPECT_NE(unmapped.find("INSERT INTO station_logins (login, station_id) VALUES "
                          "('unmapped_login', '" +
                          theirs.stationId() + "')"),
            std::string::npos)
      << unmapped;
  // A scoring worker's login is not a station's.
  addLogin("a_worker_login", "palpa_worker");
  EXPECT_NE(syncRefusal(theirs, "a_worker_login").find("login a_worker_login is not a station's"),
            std::string::npos);
  EXPECT_EQ(count("SELECT count(*) FROM sessions"), 1);
}

// kill -9 of a sync while the server is taking a session's samples: the session's
// transaction never commits, so none of it is there, and the rerun sends it whole.
TEST_F(StationSyncTest, ASyncKilledMidCopyLeavesNothingAndTheRerunCompletesIt) {
  TempDir dir;
  const std::string path = dir.file("station.db");
  {
    SessionStore store(path);
    recordSession(store, "Ada", 400000, "completed");
  }
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      SessionStore store(path);
      SessionUploader server(url());
      syncStation(store, server);
    } catch (...) {
    }
    _exit(0);
  }
  // Wait until the child's COPY is under way, then kill it without warning.
  const bool copying = s_server->waitForActiveQuery("COPY sample_blocks");
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(copying) << "the sync finished before it could be killed mid-COPY";
  ASSERT_TRUE(WIFSIGNALED(status));
  // The server notices the dead client and rolls its transaction back.
  for (int k = 0; k < 500 && count("SELECT count(*) FROM pg_stat_activity WHERE query LIKE "
                                   "'COPY sample_blocks%'") > 0;
       ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(count("SELECT count(*) FROM sessions"), 0);
  EXPECT_EQ(count("SELECT count(*) FROM samples"), 0);
  SessionStore store(path);
  SessionUploader server(url());
  const SyncReport rerun = syncStation(store, server);
  EXPECT_EQ(rerun.sent, 1);
  EXPECT_EQ(count("SELECT count(*) FROM sessions"), 1);
  EXPECT_EQ(count("SELECT count(*) FROM samples"), 400000);
}

// However a feed cuts a session's samples, the server stores them in blocks of
// kSamplesPerBlock, the last one shorter, and gives them back in order.
TEST_F(StationSyncTest, PiecesOfAnySizeAreStoredInBlocksOfAThousand) {
  TempDir dir;
  SessionStore store(dir.file("station.db"));
  const std::int64_t id = recordSession(store, "Ada", 3210, "completed");
  const std::vector<core::ServoSample> samples = store.samples(id);
  SessionUpload upload;
  upload.info = store.session(id);
  upload.sampleCount = samples.size();
  upload.samples = [&](const SampleTake& take) {
    std::size_t first = 0;
    for (const std::size_t n : {1, 999, 1500, 0, 3, 497, 210}) {
      take(std::span(samples).subspan(first, n));
      first += n;
    }
  };
  SessionUploader server(url());
  ASSERT_EQ(server.upload(upload), UploadStatus::Sent);
  pqxx::connection c(url());
  pqxx::nontransaction n(c);
  EXPECT_EQ(
      n.exec1("SELECT string_agg(sample_count::text, ' ' ORDER BY block) FROM sample_blocks")[0]
          .as<std::string>(),
      "1000 1000 1000 210");
  const std::vector<core::ServoSample> back =
      CentreSource(url()).samples(CentreSource(url()).findSession(upload.info.uuid));
  ASSERT_EQ(back.size(), samples.size());
  for (std::size_t k = 0; k < back.size(); ++k) {
    ASSERT_EQ(back[k].tick, samples[k].tick);
    ASSERT_EQ(std::memcmp(back[k].force_mN, samples[k].force_mN, sizeof back[k].force_mN), 0);
  }
  // A feed that gives fewer samples than it was said to: refused whole.
  upload.info.uuid = "00000000-0000-4000-8000-0000000000aa";
  upload.sampleCount = samples.size() + 1;
  EXPECT_THROW(server.upload(upload), LoadError);
  EXPECT_EQ(count("SELECT count(*) FROM sessions"), 1);
}

// The samples are read while they are sent: a station whose samples table holds fewer than
// its session counts (a damaged file) fails that session whole, naming both counts, and the
// sessions before it stay sent.
TEST_F(StationSyncTest, ASessionWithFewerSamplesThanItCountsIsRefusedWhole) {
  TempDir dir;
  const std::string path = dir.file("station.db");
  {
    SessionStore store(path);
    recordSession(store, "Ada", 1200, "completed");
    recordSession(store, "Grace", 2500, "completed");
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "DELETE FROM samples WHERE session_id = 2 AND tick >= 2100", nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  SessionStore store(path);
  SessionUploader server(url());
  try {
    syncStation(store, server);
    FAIL() << "a session short of samples was sent";
  } catch (const LoadError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("2100 samples read, not the 2500 the session counts"), std::string::npos)
        << message;
    EXPECT_NE(message.find(store.session(2).uuid), std::string::npos) << message;
  }
  EXPECT_EQ(count("SELECT count(*) FROM sessions"), 1);
  EXPECT_EQ(count("SELECT count(*) FROM samples"), 1200);
  EXPECT_EQ(count("SELECT count(*) FROM sample_blocks"), 2);
}

TEST_F(StationSyncTest, AStoppedServerIsAnErrorNamingItAndTheRerunCompletes) {
  TempDir dir;
  SessionStore store(dir.file("station.db"));
  recordSession(store, "Ada", 100, "completed");
  s_server->stop();
  try {
    SessionUploader server(url());
    ADD_FAILURE() << "connected to a stopped server";
  } catch (const LoadError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("cannot connect to the centre server"), std::string::npos) << message;
    EXPECT_NE(message.find(m_database), std::string::npos) << message;
  }
  // A connection that was up when the server went: the upload fails cleanly too.
  s_server->start();
  {
    SessionUploader server(url());
    s_server->stop();
    EXPECT_THROW(syncStation(store, server), LoadError);
  }
  s_server->start();
  SessionUploader server(url());
  EXPECT_EQ(syncStation(store, server).sent, 1);
  EXPECT_EQ(count("SELECT count(*) FROM samples"), 100);
}

}  // namespace
}  // namespace palpa::centre
