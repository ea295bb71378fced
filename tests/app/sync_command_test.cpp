// palpa sync through the binary, against a real PostgreSQL server: a scored session sent once
// and not again, an unreachable server said in one line with a non-zero exit, --retry's
// attempts, and a missing --server named.
#include <gtest/gtest.h>

#include <memory>
#include <pqxx/pqxx>
#include <sstream>
#include <string>

#include "../data/store_test_support.h"
#include "palpa/data/session_store.h"
#include "palpa_process.h"
#include "postgres_server.h"

namespace palpa::test {
namespace {

int lineCount(const std::string& text) {
  std::istringstream in(text);
  int lines = 0;
  for (std::string line; std::getline(in, line);) lines += line.empty() ? 0 : 1;
  return lines;
}

// A station database in `dir` holding one scored session, recorded by `palpa score`.
std::string scoredStation(const data::test::TempDir& dir) {
  const std::string db = dir.file("station.db");
  const Result r = runPalpa("score --scenario kidney_probe --trainee eve --quiet --db " + db);
  EXPECT_EQ(r.exitCode, 0) << r.output;
  return db;
}

TEST(SyncCommand, SendsAScoredSessionOnceAndSaysWhenTheServerIsUnreachable) {
  const PostgresServer server;
  data::test::TempDir dir;
  const std::string db = scoredStation(dir);
  const std::string url = "'" + server.url() + "'";

  Result r = runPalpa("sync --server " + url + " --db " + db);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("sync: 1 sent"), std::string::npos) << r.output;
  r = runPalpa("sync --db " + db, "PALPA_SERVER=" + url);  // the server from the environment
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("sync: 0 sent (0 samples"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 already on the server"), std::string::npos) << r.output;
  {
    pqxx::connection c(server.url());
    pqxx::nontransaction n(c);
    const pqxx::row row = n.exec1(
        "SELECT count(*), sum(sample_count), min(score) FROM sessions WHERE status = "
        "'completed'");
    EXPECT_EQ(row[0].as<int>(), 1);
    EXPECT_EQ(n.exec1("SELECT count(*) FROM samples")[0].as<long long>(), row[1].as<long long>());
    EXPECT_GT(row[2].as<double>(), 0.0);
  }

  const std::string nowhere = "'postgresql:///postgres?host=" + dir.file("none") + "'";
  r = runPalpa("sync --server " + nowhere + " --db " + db);
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_EQ(lineCount(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("cannot connect"), std::string::npos) << r.output;
  r = runPalpa("sync --retry 1 --server " + nowhere + " --db " + db);
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_EQ(lineCount(r.output), 2) << r.output;
  EXPECT_NE(r.output.find("retrying in 1 s (1 of 1)"), std::string::npos) << r.output;

  r = runPalpa("sync --db " + db);
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.output.find("--server"), std::string::npos) << r.output;
}

// A station syncing with a login of its own (a palpa_station member, no more), as the README
// registers it: its sessions go up; a login not yet registered is told, in one line, the SQL
// that registers it, and exits 2 having sent nothing.
TEST(SyncCommand, AStationsOwnLoginSyncsAndAnUnregisteredOneIsToldHow) {
  const PostgresServer server;
  data::test::TempDir dir;
  const std::string db = scoredStation(dir);
  // The owner's first sync (of a station with nothing to send) makes the schema.
  Result r = runPalpa("sync --server '" + server.url() + "' --db " + dir.file("empty.db"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const std::string station = data::SessionStore(db).stationId();
  {
    pqxx::connection c(server.url());
    pqxx::work w(c);
    w.exec0("CREATE ROLE bay3 LOGIN IN ROLE palpa_station");
    w.commit();
  }
  const std::string asBay3 = "'" + server.url("postgres", "bay3") + "'";
  r = runPalpa("sync --server " + asBay3 + " --db " + db);
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_EQ(lineCount(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("login bay3 uploads as no station"), std::string::npos) << r.output;
  const std::string registering = "INSERT INTO stations (id) VALUES ('" + station +
                                  "') ON CONFLICT DO NOTHING; INSERT INTO station_logins (login, "
                                  "station_id) VALUES ('bay3', '" +
                                  station + "')";
  EXPECT_NE(r.output.find(registering), std::string::npos) << r.output;
  {
    // What it says to run, run as the owner.
    pqxx::connection c(server.url());
    pqxx::work w(c);
    w.exec0(registering);
    w.commit();
  }
  r = runPalpa("sync --server " + asBay3 + " --db " + db);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("sync: 1 sent"), std::string::npos) << r.output;
  pqxx::connection c(server.url());
  pqxx::nontransaction n(c);
  EXPECT_EQ(
      n.exec1("SELECT count(*) FROM sessions WHERE station_id = " + n.quote(station))[0].as<int>(),
      1);
}

}  // namespace
}  // namespace palpa::test
