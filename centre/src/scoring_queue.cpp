#include "palpa/centre/scoring_queue.h"

#include <libpq-fe.h>

#include <charconv>
#include <cmath>
#include <vector>

#include "palpa/centre/centre_schema.h"
#include "palpa/core/load_error.h"

namespace palpa::centre {

namespace {

struct Result {
  explicit Result(PGresult* r) : result(r) {}
  ~Result() { PQclear(result); }
  Result(const Result&) = delete;
  Result& operator=(const Result&) = delete;
  PGresult* result;
};

// Doubles as query parameters in their shortest exact form; NaN as NULL (as the station
// stores it), infinities as PostgreSQL spells them.
std::optional<std::string> doubleText(double v) {
  if (std::isnan(v)) return std::nullopt;
  if (std::isinf(v)) return std::string(v > 0 ? "Infinity" : "-Infinity");
  char text[32];
  const std::to_chars_result r = std::to_chars(text, text + sizeof text, v);
  return std::string(text, r.ptr);
}

std::string trimmed(std::string message) {
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) {
    message.pop_back();
  }
  return message;
}

// Runs `sql` with text parameters (nullopt: NULL); throws naming `what` unless it succeeded.
std::unique_ptr<Result> run(PGconn* conn, const std::string& url, const std::string& what,
                            const char* sql,
                            const std::vector<std::optional<std::string>>& parameters = {}) {
  std::vector<const char*> values;
  values.reserve(parameters.size());
  for (const std::optional<std::string>& p : parameters) values.push_back(p ? p->c_str() : nullptr);
  auto result = std::make_unique<Result>(PQexecParams(conn, sql, static_cast<int>(values.size()),
                                                      nullptr, values.data(), nullptr, nullptr, 0));
  const ExecStatusType status = PQresultStatus(result->result);
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
    const char* message =
        result->result != nullptr ? PQresultErrorMessage(result->result) : PQerrorMessage(conn);
    throw LoadError(url, 0, what + ": " + trimmed(message));
  }
  return result;
}

// Rows a statement touched (UPDATE ... RETURNING or not).
std::int64_t affected(const Result& r) {
  const char* n = PQcmdTuples(r.result);
  return n != nullptr && *n != '\0' ? std::stoll(n) : 0;
}

// The queue's one way in, shared by every worker: the partial index sessions_unscored
// (started, WHERE score IS NULL) finds the candidates oldest first. SKIP LOCKED passes over a
// row another worker's claim is updating right now instead of waiting for it; a row whose
// claim was committed meanwhile is checked again against the WHERE (READ COMMITTED's
// re-check of an updated row), so its live claim excludes it. One statement: its own
// transaction, holding the row lock only while it runs.
constexpr const char* kClaimSql =
    "WITH next AS ("
    " SELECT uuid FROM sessions"
    " WHERE score IS NULL AND status IN ('completed', 'interrupted')"
    " AND (claimed_until IS NULL OR claimed_until < now())"
    " ORDER BY started, id LIMIT 1 FOR UPDATE SKIP LOCKED)"
    " UPDATE sessions s SET claimed_by = $1,"
    " claimed_until = now() + make_interval(secs => $2::double precision)"
    " FROM next WHERE s.uuid = next.uuid"
    " RETURNING s.uuid, s.id, s.sample_count";

// Holding the claim is claimed_by naming this worker, whether or not its lease has run out:
// a session whose lease expired but that nobody took over is still this worker's to finish,
// and a worker that took it over has overwritten claimed_by (under the row's lock, which
// these statements wait for).
constexpr const char* kRenewSql =
    "UPDATE sessions SET claimed_until = now() + make_interval(secs => $3::double precision)"
    " WHERE uuid = $1::uuid AND claimed_by = $2";

constexpr const char* kFinishSql =
    "UPDATE sessions SET score = $3::double precision, breakdown = $4::jsonb,"
    " scored_at = now(), claimed_by = NULL, claimed_until = NULL"
    " WHERE uuid = $1::uuid AND claimed_by = $2";

constexpr const char* kReleaseSql =
    "UPDATE sessions SET claimed_by = NULL,"
    " claimed_until = CASE WHEN $3::double precision > 0"
    " THEN now() + make_interval(secs => $3::double precision) END"
    " WHERE uuid = $1::uuid AND claimed_by = $2";

}  // namespace

struct ScoringQueue::Connection {
  explicit Connection(PGconn* c) : conn(c) {}
  ~Connection() { PQfinish(conn); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  PGconn* conn;
};

ScoringQueue::ScoringQueue(const std::string& url, std::string workerName, double lease_s)
    : m_url(redactedUrl(url)), m_workerName(std::move(workerName)), m_lease_s(lease_s) {
  if (!(lease_s > 0.0) || !std::isfinite(lease_s)) {
    throw LoadError(m_url, 0,
                    "a scoring worker's lease must be a positive number of seconds, not " +
                        std::to_string(lease_s));
  }
  if (m_workerName.empty()) throw LoadError(m_url, 0, "a scoring worker needs a name");
  m_leaseText = *doubleText(lease_s);
  PGconn* conn = PQconnectdb(url.c_str());
  m_connection = std::make_unique<Connection>(conn);
  if (conn == nullptr || PQstatus(conn) != CONNECTION_OK) {
    throw LoadError(m_url, 0,
                    "cannot connect to the centre server: " +
                        trimmed(conn != nullptr ? PQerrorMessage(conn) : "out of memory"));
  }
}

ScoringQueue::~ScoringQueue() = default;

ScoringQueue::Connection& ScoringQueue::connection(const std::string& what) {
  PGconn* conn = m_connection->conn;
  if (PQstatus(conn) != CONNECTION_OK) {
    // Lost since the last call (a server restart, a network cut): every call is a transaction
    // of its own, so there is nothing to resume, only the connection to open again.
    PQreset(conn);
    if (PQstatus(conn) != CONNECTION_OK) {
      throw LoadError(
          m_url, 0,
          what + ": cannot reconnect to the centre server: " + trimmed(PQerrorMessage(conn)));
    }
  }
  return *m_connection;
}

std::optional<Claim> ScoringQueue::claimNext() {
  const std::string what = "claiming a session to score as worker " + m_workerName;
  PGconn* conn = connection(what).conn;
  const std::unique_ptr<Result> r = run(conn, m_url, what, kClaimSql, {m_workerName, m_leaseText});
  if (PQntuples(r->result) == 0) return std::nullopt;
  Claim claim;
  claim.uuid = PQgetvalue(r->result, 0, 0);
  claim.id = std::stoll(PQgetvalue(r->result, 0, 1));
  claim.sampleCount = std::stoll(PQgetvalue(r->result, 0, 2));
  return claim;
}

bool ScoringQueue::renew(const std::string& uuid) {
  const std::string what = "renewing worker " + m_workerName + "'s claim on session " + uuid;
  PGconn* conn = connection(what).conn;
  return affected(*run(conn, m_url, what, kRenewSql, {uuid, m_workerName, m_leaseText})) == 1;
}

bool ScoringQueue::finish(const std::string& uuid, double score, const std::string& breakdownJson,
                          std::span<const data::Metric> metrics) {
  const std::string what = "writing worker " + m_workerName + "'s score of session " + uuid;
  if (!(score >= 0.0 && score <= 100.0)) {
    throw LoadError(m_url, 0, what + ": the score " + std::to_string(score) + " is not in 0..100");
  }
  PGconn* conn = connection(what).conn;
  run(conn, m_url, what, "BEGIN");
  try {
    // The session row first: its lock orders this against a worker taking the claim over, and
    // if the claim is gone nothing else is touched.
    const std::unique_ptr<Result> scored =
        run(conn, m_url, what, kFinishSql,
            {uuid, m_workerName, doubleText(score),
             breakdownJson.empty() ? std::nullopt : std::optional<std::string>(breakdownJson)});
    if (affected(*scored) != 1) {
      run(conn, m_url, what, "ROLLBACK");
      return false;
    }
    run(conn, m_url, what, "DELETE FROM metrics WHERE session_uuid = $1::uuid", {uuid});
    if (!metrics.empty()) {
      // All the metrics in one statement (a scoring has a few dozen): one round trip.
      std::string sql = "INSERT INTO metrics (session_uuid, name, value, unit) VALUES ";
      std::vector<std::optional<std::string>> parameters = {uuid};
      for (const data::Metric& m : metrics) {
        const std::size_t at = parameters.size() + 1;
        sql += (at > 2 ? ", ($1::uuid, $" : "($1::uuid, $") + std::to_string(at) + ", $" +
               std::to_string(at + 1) + "::double precision, $" + std::to_string(at + 2) + ")";
        parameters.push_back(m.name);
        parameters.push_back(doubleText(m.value));
        parameters.push_back(m.unit);
      }
      run(conn, m_url, what, sql.c_str(), parameters);
    }
    run(conn, m_url, what, "COMMIT");
  } catch (...) {
    // Nothing of a failed finish stays; the claim is still this worker's until its lease ends.
    if (PQtransactionStatus(conn) != PQTRANS_IDLE) Result(PQexec(conn, "ROLLBACK"));
    throw;
  }
  return true;
}

void ScoringQueue::release(const std::string& uuid, double retryAfter_s) {
  const std::string what = "releasing worker " + m_workerName + "'s claim on session " + uuid;
  if (!(retryAfter_s >= 0.0) || !std::isfinite(retryAfter_s)) {
    throw LoadError(m_url, 0,
                    what + ": the retry delay " + std::to_string(retryAfter_s) +
                        " s is not a non-negative number of seconds");
  }
  PGconn* conn = connection(what).conn;
  run(conn, m_url, what, kReleaseSql, {uuid, m_workerName, doubleText(retryAfter_s)});
}

}  // namespace palpa::centre
