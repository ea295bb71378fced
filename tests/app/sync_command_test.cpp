// palpa sync through the binary, against a real PostgreSQL server: a scored session sent once
// and not again, an unreachable server said in one line with a non-zero exit, --retry's
// attempts, and a missing --server named.
#include <gtest/gtest.h>

#include <memory>
#include <pqxx/pqxx>
#include <sstream>
#include <string>

#include "../data/store_test_support.h"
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

TEST(SyncCommand, SendsAScoredSessionOnceAndSaysWhenTheServerIsUnreachable) {
  const PostgresServer server;
  data::test::TempDir dir;
  const std::string db = dir.file("station.db");
  Result r = runPalpa("score --scenario kidney_probe --trainee eve --quiet --db " + db);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const std::string url = "'" + server.url() + "'";

  r = runPalpa("sync --server " + url + " --db " + db);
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

}  // namespace
}  // namespace palpa::test
