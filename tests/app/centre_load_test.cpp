// A training centre under load, through the palpa binary on a real PostgreSQL server: 8
// station processes each syncing 20 sessions of 30 s at once while 2 scoring workers run
// (every session arrives exactly once with its sample count exact, and is scored exactly
// once); and the server stopped in the middle of a sync (a clear error, then a rerun that
// completes, nothing partial and nothing twice).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <pqxx/pqxx>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../data/store_test_support.h"
#include "palpa/centre/centre_schema.h"
#include "palpa_process.h"
#include "postgres_server.h"

namespace palpa::test {
namespace {

using data::SessionStore;

std::string fileText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A station's database with `sessions` finished sessions of `samples` ticks each, recorded
// against the built-in liver_retract scenario (so that a worker can score them).
void recordStation(const std::string& path, const std::string& trainee, int sessions,
                   std::uint64_t samples) {
  SessionStore store(path);
  data::SessionStart start = data::test::sessionStart(trainee);
  start.scenario = "liver_retract";
  start.scenarioJson =
      fileText(std::string(PALPA_SOURCE_DIR) + "/data/scenarios/liver_retract.json");
  std::vector<core::ServoSample> batch;
  for (int k = 0; k < sessions; ++k) {
    const std::int64_t id = store.beginSession(start);
    for (std::uint64_t t = 0; t < samples; ++t) {
      batch.push_back(data::test::sampleAt(t));
      if (batch.size() == 10000 || t + 1 == samples) {
        store.appendSamples(id, batch);
        batch.clear();
      }
    }
    store.endSession(id, "completed");
  }
}

// Starts `palpa args` in the background; its output goes to `log`.
pid_t spawnPalpa(const std::string& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string command = std::string(PALPA_BINARY) + " " + args + " > " + log + " 2>&1";
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

int waitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::int64_t count(const PostgresServer& server, const std::string& sql) {
  pqxx::connection c(server.url());
  pqxx::nontransaction n(c);
  return n.exec1(sql)[0].as<std::int64_t>();
}

TEST(CentreLoad, EightStationsSyncingWhileTwoWorkersScoreEverySessionExactlyOnce) {
  const PostgresServer server;
  data::test::TempDir dir;
  constexpr int kStations = 8, kSessions = 20;
  constexpr std::uint64_t kSamples = 30000;  // 30 s at 1 kHz
  for (int s = 0; s < kStations; ++s) {
    recordStation(dir.file("station" + std::to_string(s) + ".db"), "trainee " + std::to_string(s),
                  kSessions, kSamples);
  }
  const std::string url = "'" + server.url() + "'";
  // The schema first, as a centre's administrator would: a sync migrates an empty server, but
  // eight at once would wait on each other's migration lock for nothing.
  centre::CentreDb(server.url()).migrate();
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<pid_t> stations, workers;
  for (int s = 0; s < kStations; ++s) {
    stations.push_back(spawnPalpa(
        "sync --quiet --server " + url + " --db " + dir.file("station" + std::to_string(s) + ".db"),
        dir.file("sync" + std::to_string(s) + ".log")));
  }
  for (int w = 0; w < 2; ++w) {
    workers.push_back(spawnPalpa("score --all --worker --jobs 1 --idle 5 --server " + url,
                                 dir.file("worker" + std::to_string(w) + ".log")));
  }
  for (std::size_t s = 0; s < stations.size(); ++s) {
    EXPECT_EQ(waitExit(stations[s]), 0) << fileText(dir.file("sync" + std::to_string(s) + ".log"));
  }
  const double synced_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (std::size_t w = 0; w < workers.size(); ++w) {
    EXPECT_EQ(waitExit(workers[w]), 0) << fileText(dir.file("worker" + std::to_string(w) + ".log"));
  }
  const double scored_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::int64_t total = kStations * kSessions;
  EXPECT_EQ(count(server, "SELECT count(*) FROM sessions"), total);
  EXPECT_EQ(count(server, "SELECT count(DISTINCT uuid) FROM sessions"), total);
  EXPECT_EQ(count(server, "SELECT count(*) FROM samples"),
            total * static_cast<std::int64_t>(kSamples));
  EXPECT_EQ(count(server,
                  "SELECT count(*) FROM sessions s WHERE sample_count <> (SELECT count(*) "
                  "FROM samples WHERE session_uuid = s.uuid)"),
            0);
  EXPECT_EQ(count(server,
                  "SELECT count(*) FROM sessions WHERE score IS NOT NULL AND scored_at "
                  "IS NOT NULL AND claimed_by IS NULL"),
            total);
  // Scored once: each session's metrics are one scoring's (a second would have replaced them,
  // and the two workers' logs add up to the total).
  EXPECT_EQ(count(server,
                  "SELECT count(*) FROM (SELECT session_uuid, name FROM metrics GROUP BY "
                  "1, 2 HAVING count(*) > 1) d"),
            0);
  int scored = 0;
  for (int w = 0; w < 2; ++w) {
    const std::string log = fileText(dir.file("worker" + std::to_string(w) + ".log"));
    const std::size_t at = log.find("scored ");
    ASSERT_NE(at, std::string::npos) << log;
    scored += std::stoi(log.substr(at + 7));
  }
  EXPECT_EQ(scored, total);
  std::printf(
      "load: %d stations x %d sessions x %llu samples synced in %.1f s (%.0f samples/s), "
      "all scored by 2 workers in %.1f s\n",
      kStations, kSessions, static_cast<unsigned long long>(kSamples), synced_s,
      static_cast<double>(total) * static_cast<double>(kSamples) / synced_s, scored_s);
}

TEST(CentreLoad, AServerStoppedMidSyncIsAClearErrorAndTheRerunCompletes) {
  PostgresServer server;
  data::test::TempDir dir;
  const std::string db = dir.file("station.db");
  recordStation(db, "Ada", 3, 200000);
  const std::string url = "'" + server.url() + "'";
  centre::CentreDb(server.url()).migrate();
  const pid_t sync = spawnPalpa("sync --server " + url + " --db " + db, dir.file("sync.log"));
  const bool copying = server.waitForActiveQuery("COPY sample_blocks");
  server.stop();
  const int code = waitExit(sync);
  const std::string log = fileText(dir.file("sync.log"));
  ASSERT_TRUE(copying) << log;
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("palpa: "), std::string::npos) << log;
  EXPECT_NE(log.find("sending session"), std::string::npos) << log;
  server.start();
  const std::int64_t before = count(server, "SELECT count(*) FROM sessions");
  EXPECT_LT(before, 3);
  // What is there is whole: no session without all its samples.
  EXPECT_EQ(count(server, "SELECT count(*) FROM samples"), before * 200000);
  const Result rerun = runPalpa("sync --server " + url + " --db " + db);
  EXPECT_EQ(rerun.exitCode, 0) << rerun.output;
  EXPECT_NE(rerun.output.find("sync: " + std::to_string(3 - before) + " sent"), std::string::npos)
      << rerun.output;
  EXPECT_EQ(count(server, "SELECT count(*) FROM sessions"), 3);
  EXPECT_EQ(count(server, "SELECT count(*) FROM samples"), 600000);
}

}  // namespace
}  // namespace palpa::test
