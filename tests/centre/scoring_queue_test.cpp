// The scoring queue against a real PostgreSQL server, with sessions a real station store
// recorded and syncStation uploaded: workers claiming in turn get distinct sessions, oldest
// first, and only finished unscored ones; two threads claiming and finishing at once score
// every session exactly once; a lease that ran out goes to another worker and the first
// worker's finish writes nothing; a worker killed (kill -9) mid-score loses its session to
// another after the lease; a palpa_worker login may claim and finish but not touch samples;
// a stopped server is an error naming it without password, and the queue reconnects after.
#include "palpa/centre/scoring_queue.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <memory>
#include <pqxx/pqxx>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../data/store_test_support.h"
#include "palpa/centre/centre_schema.h"
#include "palpa/centre/session_upload.h"
#include "palpa/centre/station_sync.h"
#include "palpa/core/load_error.h"
#include "postgres_server.h"

namespace palpa::centre {
namespace {

using data::SessionStore;
using data::test::sampleAt;
using data::test::sessionStart;
using data::test::TempDir;
using test::PostgresServer;

// Long enough that no claim of the tests' that is meant to stay live runs out (in s).
constexpr double kLongLease_s = 60.0;

const data::Metric kMetrics[] = {{"peak_force_N", 1.25, "N"}, {"path_length_mm", 312.5, "mm"}};

class ScoringQueueTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { s_server = std::make_unique<PostgresServer>(); }
  static void TearDownTestSuite() { s_server.reset(); }

  void SetUp() override {
    ASSERT_NE(s_server, nullptr);
    if (!s_server->running()) s_server->start();
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    m_database = "q_";
    for (char c : std::string(info->name())) m_database += static_cast<char>(std::tolower(c));
    {
      pqxx::connection admin(s_server->url());
      pqxx::nontransaction n(admin);
      n.exec0("DROP DATABASE IF EXISTS " + m_database);
      n.exec0("CREATE DATABASE " + m_database);
    }
    CentreDb(url()).migrate();
  }

  std::string url(const std::string& user = "postgres") const {
    return s_server->url(m_database, user);
  }

  // `count` finished, unscored sessions of 20 samples each recorded at a station and synced:
  // their uuids in start order.
  std::vector<std::string> uploadSessions(int count) {
    TempDir dir;
    SessionStore store(dir.file("station.db"));
    std::vector<std::string> uuids;
    for (int k = 0; k < count; ++k) {
      const std::int64_t id = store.beginSession(sessionStart("trainee " + std::to_string(k % 3)));
      std::vector<core::ServoSample> samples;
      for (std::uint64_t t = 0; t < 20; ++t) samples.push_back(sampleAt(t));
      store.appendSamples(id, samples);
      store.endSession(id, k % 2 == 0 ? "completed" : "interrupted");
      uuids.push_back(store.session(id).uuid);
    }
    SessionUploader server(url());
    const SyncReport report = syncStation(store, server);
    EXPECT_EQ(report.sent, count);
    return uuids;
  }

  std::int64_t count(const std::string& sql) {
    pqxx::connection c(url());
    pqxx::nontransaction n(c);
    return n.exec1(sql)[0].as<std::int64_t>();
  }

  std::string text(const std::string& sql) {
    pqxx::connection c(url());
    pqxx::nontransaction n(c);
    const pqxx::field f = n.exec1(sql)[0];
    return f.is_null() ? "NULL" : f.as<std::string>();
  }

  static std::unique_ptr<PostgresServer> s_server;
  std::string m_database;
};

std::unique_ptr<PostgresServer> ScoringQueueTest::s_server;

TEST_F(ScoringQueueTest, TwoWorkersClaimingInTurnGetTenDistinctSessionsOldestFirstThenNone) {
  const std::vector<std::string> uuids = uploadSessions(10);
  // Not to be claimed: a session scored already, a failed one and one still running (set as
  // the owner, since a station only uploads finished ones).
  {
    TempDir dir;
    SessionStore store(dir.file("other.db"));
    const std::int64_t scored = store.beginSession(sessionStart("Grace"));
    store.writeScore(scored, kMetrics, 75.0, "{}");
    store.endSession(scored, "completed");
    std::vector<std::string> others;
    for (int k = 0; k < 2; ++k) {
      const std::int64_t id = store.beginSession(sessionStart("Grace"));
      store.endSession(id, "completed");
      others.push_back(store.session(id).uuid);
    }
    SessionUploader server(url());
    EXPECT_EQ(syncStation(store, server).sent, 3);
    pqxx::connection c(url());
    pqxx::work w(c);
    w.exec_params0("UPDATE sessions SET status = 'failed' WHERE uuid = $1", others[0]);
    w.exec_params0("UPDATE sessions SET status = 'running' WHERE uuid = $1", others[1]);
    w.commit();
  }
  ScoringQueue a(url(), "worker-a", kLongLease_s);
  ScoringQueue b(url(), "worker-b", kLongLease_s);
  std::vector<std::string> claimed;
  std::int64_t lastId = 0;
  for (int k = 0; k < 10; ++k) {
    ScoringQueue& worker = k % 2 == 0 ? a : b;
    const std::optional<Claim> claim = worker.claimNext();
    ASSERT_TRUE(claim.has_value()) << "claim " << k;
    EXPECT_EQ(claim->sampleCount, 20);
    // Oldest first: the station's start order, which the upload's ids follow.
    EXPECT_EQ(claim->uuid, uuids[static_cast<std::size_t>(k)]);
    EXPECT_GT(claim->id, lastId);
    lastId = claim->id;
    claimed.push_back(claim->uuid);
  }
  EXPECT_EQ(std::set<std::string>(claimed.begin(), claimed.end()).size(), 10u);
  EXPECT_FALSE(a.claimNext().has_value());
  EXPECT_FALSE(b.claimNext().has_value());
  EXPECT_EQ(count("SELECT count(*) FROM sessions WHERE claimed_by = 'worker-a' AND "
                  "claimed_until > now() + interval '50 seconds'"),
            5);
  EXPECT_EQ(count("SELECT count(*) FROM sessions WHERE claimed_by = 'worker-b'"), 5);
  EXPECT_EQ(count("SELECT count(*) FROM sessions WHERE claimed_by IS NULL"), 3);

  // A released claim is anyone's again at once; with a retry delay, only after it.
  a.release(claimed[0]);
  b.release(claimed[2]);  // not b's: nothing happens
  const std::optional<Claim> again = b.claimNext();
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->uuid, claimed[0]);
  b.release(claimed[0], kLongLease_s);
  EXPECT_FALSE(a.claimNext().has_value());
  EXPECT_EQ(text("SELECT count(*) FROM sessions WHERE claimed_by IS NULL AND claimed_until > "
                 "now() AND uuid = '" +
                 claimed[0] + "'"),
            "1");
}

TEST_F(ScoringQueueTest, TwoThreadsClaimingAndFinishingAtOnceScoreEverySessionExactlyOnce) {
  const std::vector<std::string> uuids = uploadSessions(40);
  std::atomic<int> finished{0};
  std::vector<std::string> scoredBy[2];
  std::string errors[2];
  std::atomic<bool> go{false};
  std::vector<std::thread> workers;
  for (int w = 0; w < 2; ++w) {
    workers.emplace_back([&, w] {
      try {
        ScoringQueue queue(url(), "thread-" + std::to_string(w), kLongLease_s);
        while (!go) std::this_thread::yield();
        while (const std::optional<Claim> claim = queue.claimNext()) {
          EXPECT_TRUE(queue.renew(claim->uuid));
          const double score = 50.0 + w;
          if (queue.finish(claim->uuid, score, R"({"worker":)" + std::to_string(w) + "}",
                           kMetrics)) {
            ++finished;
            scoredBy[w].push_back(claim->uuid);
          }
        }
      } catch (const std::exception& e) {
        errors[w] = e.what();
      }
    });
  }
  go = true;
  for (std::thread& t : workers) t.join();
  EXPECT_EQ(errors[0], "");
  EXPECT_EQ(errors[1], "");
  EXPECT_EQ(finished.load(), 40);
  std::set<std::string> all(scoredBy[0].begin(), scoredBy[0].end());
  all.insert(scoredBy[1].begin(), scoredBy[1].end());
  EXPECT_EQ(all, std::set<std::string>(uuids.begin(), uuids.end()));
  EXPECT_EQ(scoredBy[0].size() + scoredBy[1].size(), 40u) << "a session was finished twice";
  EXPECT_EQ(count("SELECT count(*) FROM sessions WHERE scored_at IS NOT NULL"), 40);
  EXPECT_EQ(count("SELECT count(*) FROM sessions WHERE claimed_by IS NOT NULL OR claimed_until "
                  "IS NOT NULL"),
            0);
  // Each session's score and breakdown are those of the worker that finished it.
  EXPECT_EQ(count("SELECT count(*) FROM sessions WHERE score - 50 <> (breakdown->>'worker')::int"),
            0);
  EXPECT_EQ(count("SELECT count(*) FROM metrics"), 40 * 2);
  EXPECT_EQ(count("SELECT count(DISTINCT session_uuid) FROM metrics"), 40);
  std::printf("thread 0 scored %zu sessions, thread 1 %zu\n", scoredBy[0].size(),
              scoredBy[1].size());
}

TEST_F(ScoringQueueTest, AnExpiredLeaseGoesToAnotherWorkerAndTheFirstOnesFinishWritesNothing) {
  const std::string uuid = uploadSessions(1)[0];
  {
    // Metrics the session came with: a finish replaces them, a lost one leaves them.
    pqxx::connection c(url());
    pqxx::work w(c);
    w.exec_params0(
        "INSERT INTO metrics (session_uuid, name, value, unit) VALUES ($1, 'old', 1, "
        "'1')",
        uuid);
    w.commit();
  }
  ScoringQueue slow(url(), "slow", 0.2);
  ScoringQueue other(url(), "other", kLongLease_s);
  const std::optional<Claim> first = slow.claimNext();
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->uuid, uuid);
  EXPECT_FALSE(other.claimNext().has_value()) << "a live claim was taken";
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  const std::optional<Claim> taken = other.claimNext();
  ASSERT_TRUE(taken.has_value());
  EXPECT_EQ(taken->uuid, uuid);

  EXPECT_FALSE(slow.renew(uuid));
  EXPECT_FALSE(slow.finish(uuid, 10.0, R"({"by":"slow"})", kMetrics));
  slow.release(uuid);  // not its claim any more: nothing happens
  EXPECT_EQ(text("SELECT score FROM sessions"), "NULL");
  EXPECT_EQ(text("SELECT scored_at FROM sessions"), "NULL");
  EXPECT_EQ(text("SELECT claimed_by FROM sessions"), "other");
  EXPECT_EQ(text("SELECT string_agg(name, ',') FROM metrics"), "old");

  EXPECT_TRUE(other.renew(uuid));
  EXPECT_TRUE(other.finish(uuid, 90.5, R"({"by":"other"})", kMetrics));
  EXPECT_EQ(text("SELECT score FROM sessions"), "90.5");
  EXPECT_EQ(text("SELECT breakdown->>'by' FROM sessions"), "other");
  EXPECT_EQ(text("SELECT string_agg(name || '=' || value || unit, ',' ORDER BY name) FROM metrics"),
            "path_length_mm=312.5mm,peak_force_N=1.25N");
  EXPECT_EQ(text("SELECT claimed_by FROM sessions"), "NULL");
  // Finished: nobody's to claim, renew or finish again.
  EXPECT_FALSE(other.claimNext().has_value());
  EXPECT_FALSE(other.renew(uuid));
  EXPECT_FALSE(other.finish(uuid, 1.0, "{}", kMetrics));
  EXPECT_EQ(text("SELECT score FROM sessions"), "90.5");
}

TEST_F(ScoringQueueTest, AWorkerKilledMidScoreLosesItsSessionToAnotherAfterTheLease) {
  const std::vector<std::string> uuids = uploadSessions(2);
  constexpr double kLease_s = 1.5;
  int pipeFds[2];
  ASSERT_EQ(pipe(pipeFds), 0);
  // Before the child's claim: its lease lasts at least until forkedAt + kLease_s.
  const auto forkedAt = std::chrono::steady_clock::now();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(pipeFds[0]);
    try {
      ScoringQueue doomed(url(), "doomed", kLease_s);
      const std::optional<Claim> claim = doomed.claimNext();
      const std::string said = claim ? claim->uuid : std::string("none");
      if (write(pipeFds[1], said.data(), said.size()) < 0) _exit(2);
      close(pipeFds[1]);
      for (;;) pause();  // "scoring" until killed
    } catch (...) {
    }
    _exit(1);
  }
  close(pipeFds[1]);
  char buffer[64] = {};
  const ssize_t n = read(pipeFds[0], buffer, sizeof buffer - 1);
  close(pipeFds[0]);
  const auto claimedAt = std::chrono::steady_clock::now();
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_GT(n, 0);
  const std::string claimed(buffer, static_cast<std::size_t>(n));
  ASSERT_EQ(claimed, uuids[0]);
  EXPECT_EQ(text("SELECT claimed_by FROM sessions WHERE uuid = '" + claimed + "'"), "doomed");

  ScoringQueue survivor(url(), "survivor", kLongLease_s);
  // While the dead worker's lease lasts, its session is not handed out; the other one is.
  std::optional<Claim> meanwhile = survivor.claimNext();
  if (std::chrono::steady_clock::now() - forkedAt < std::chrono::duration<double>(kLease_s)) {
    ASSERT_TRUE(meanwhile.has_value());
    EXPECT_EQ(meanwhile->uuid, uuids[1]);
  }
  // After it (claimedAt is after the child's claim committed), the session is claimable.
  std::this_thread::sleep_until(claimedAt + std::chrono::duration<double>(kLease_s + 0.2));
  std::optional<Claim> after = meanwhile;  // a slow machine's: the lease had gone already
  if (!after || after->uuid != claimed) after = survivor.claimNext();
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->uuid, claimed);
  EXPECT_TRUE(survivor.finish(claimed, 64.0, "{}", kMetrics));
  EXPECT_EQ(text("SELECT score FROM sessions WHERE uuid = '" + claimed + "'"), "64");
  EXPECT_EQ(text("SELECT claimed_by FROM sessions WHERE uuid = '" + claimed + "'"), "NULL");
}

TEST_F(ScoringQueueTest, AWorkerLoginClaimsAndFinishesButCannotTouchSamples) {
  const std::string uuid = uploadSessions(1)[0];
  {
    pqxx::connection c(url());
    pqxx::nontransaction n(c);
    // Login roles belong to the cluster: made once, whichever database asks first.
    n.exec0(
        "DO $$ BEGIN IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = 'w') THEN "
        "CREATE ROLE w LOGIN IN ROLE palpa_worker; END IF; END $$");
  }
  ScoringQueue queue(url("w"), "w-1", kLongLease_s);
  const std::optional<Claim> claim = queue.claimNext();
  ASSERT_TRUE(claim.has_value());
  EXPECT_EQ(claim->uuid, uuid);
  EXPECT_TRUE(queue.renew(uuid));
  // A lost claim fails the same way for the login as for the owner.
  EXPECT_FALSE(queue.finish("00000000-0000-4000-8000-000000000000", 1.0, "{}", kMetrics));
  EXPECT_TRUE(queue.finish(uuid, 77.25, R"({"items":[]})", kMetrics));
  EXPECT_EQ(text("SELECT score FROM sessions"), "77.25");
  EXPECT_EQ(count("SELECT count(*) FROM metrics"), 2);
  // A second scoring (re-claimed after an owner reset the score) replaces the metrics.
  {
    pqxx::connection c(url());
    pqxx::work w(c);
    w.exec0("UPDATE sessions SET score = NULL, scored_at = NULL");
    w.commit();
  }
  ASSERT_TRUE(queue.claimNext().has_value());
  const data::Metric one[] = {{"peak_force_N", 2.5, "N"}};
  EXPECT_TRUE(queue.finish(uuid, 80.0, "{}", one));
  EXPECT_EQ(text("SELECT string_agg(name || '=' || value, ',') FROM metrics"), "peak_force_N=2.5");

  pqxx::connection worker(url("w"));
  {
    pqxx::work w(worker);
    EXPECT_THROW(w.exec0("UPDATE sample_blocks SET fx_mN = '{1}'"), pqxx::insufficient_privilege);
  }
  {
    pqxx::work w(worker);
    EXPECT_THROW(w.exec0("DELETE FROM sample_blocks"), pqxx::insufficient_privilege);
  }
  {
    pqxx::work w(worker);
    EXPECT_THROW(w.exec0("UPDATE sessions SET sample_count = 0"), pqxx::insufficient_privilege);
  }
  EXPECT_EQ(count("SELECT count(*) FROM samples"), 20);
}

TEST_F(ScoringQueueTest, AStoppedServerIsAnErrorNamingItWithoutPasswordAndTheQueueReconnects) {
  const std::string uuid = uploadSessions(1)[0];
  // The test server trusts every local login, so the password is never checked: only shown.
  const std::string withPassword = url() + "&password=s3cret";
  ScoringQueue queue(withPassword, "worker", kLongLease_s);
  EXPECT_EQ(queue.url(), url());
  s_server->stop();
  try {
    queue.claimNext();
    ADD_FAILURE() << "claimed from a stopped server";
  } catch (const LoadError& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.file(), url());
    EXPECT_EQ(message.find("s3cret"), std::string::npos) << message;
    EXPECT_NE(message.find("claiming a session"), std::string::npos) << message;
  }
  try {
    ScoringQueue later(withPassword, "worker", kLongLease_s);
    ADD_FAILURE() << "connected to a stopped server";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), url());
    EXPECT_NE(std::string(e.what()).find("cannot connect"), std::string::npos) << e.what();
  }
  s_server->start();
  const std::optional<Claim> claim = queue.claimNext();
  ASSERT_TRUE(claim.has_value());
  EXPECT_EQ(claim->uuid, uuid);
  EXPECT_THROW(queue.finish(uuid, 101.0, "{}", kMetrics), LoadError);
  EXPECT_THROW(queue.finish(uuid, 50.0, "not json", kMetrics), LoadError);
  EXPECT_EQ(text("SELECT score FROM sessions"), "NULL");
  EXPECT_EQ(text("SELECT claimed_by FROM sessions"), "worker") << "a failed finish keeps the claim";
  EXPECT_TRUE(queue.finish(uuid, 50.0, "{}", kMetrics));
  EXPECT_THROW(ScoringQueue(url(), "worker", 0.0), LoadError);
  EXPECT_THROW(ScoringQueue(url(), "", 1.0), LoadError);
}

}  // namespace
}  // namespace palpa::centre
