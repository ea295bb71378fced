#include "palpa/centre/centre_source.h"

#include <array>
#include <charconv>
#include <cmath>

#include "palpa/centre/sample_block.h"
#include "palpa/core/load_error.h"
#include "palpa/data/sample_fields.h"
#include "pg_connection.h"

namespace palpa::centre {
namespace {

// A TIMESTAMPTZ as the stations write their times: UTC, ISO 8601, milliseconds.
std::string isoUtc(const std::string& column) {
  return "to_char(" + column + " AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS.MS\"Z\"')";
}

const std::string& sessionSelect() {
  static const std::string sql =
      "SELECT s.id, t.name, coalesce(s.scenario_name, ''), s.organ_name, s.device, "
      "s.app_version, s.status, " +
      isoUtc("s.started") + ", coalesce(" + isoUtc("s.ended") +
      ", ''), s.sample_count, s.score, coalesce(s.scenario_definition::text, ''), "
      "s.organ_parameters::text, s.parameters::text, s.uuid::text, s.station_id "
      "FROM sessions s JOIN trainees t ON t.id = s.trainee_id ";
  return sql;
}

data::SessionInfo readSession(const PgResult& r, int row) {
  data::SessionInfo s;
  s.id = r.integer(row, 0);
  s.trainee = r.text(row, 1);
  s.scenario = r.text(row, 2);
  s.organ = r.text(row, 3);
  s.device = r.text(row, 4);
  s.appVersion = r.text(row, 5);
  s.status = r.text(row, 6);
  s.started = r.text(row, 7);
  s.ended = r.text(row, 8);
  s.samples = r.integer(row, 9);
  if (!r.isNull(row, 10)) s.score = r.real(row, 10);
  s.scenarioJson = r.text(row, 11);
  s.organJson = r.text(row, 12);
  s.parametersJson = r.text(row, 13);
  s.uuid = r.text(row, 14);
  s.station = r.text(row, 15);
  return s;
}

}  // namespace

CentreSource::CentreSource(const std::string& url)
    : m_connection(std::make_unique<PgConnection>(url)) {
  const PgResult schema = m_connection->exec("reading the schema version",
                                             "SELECT to_regclass('schema_version') IS NOT NULL");
  if (schema.text(0, 0) != "t") {
    throw LoadError(where(), 0,
                    "not a palpa centre database: it has no sessions yet (a station's "
                    "`palpa sync` gives it the schema)");
  }
}

CentreSource::~CentreSource() = default;

const std::string& CentreSource::where() const noexcept {
  return m_connection->url();
}

std::vector<data::TraineeInfo> CentreSource::trainees() const {
  const PgResult r = m_connection->exec(
      "listing the trainees",
      "SELECT t.id, t.name, " + isoUtc("t.created") +
          ", count(s.uuid) FROM trainees t LEFT JOIN sessions s ON s.trainee_id = t.id "
          "GROUP BY t.id ORDER BY t.name");
  std::vector<data::TraineeInfo> out;
  for (int row = 0; row < r.rows(); ++row) {
    out.push_back(
        {r.integer(row, 0), r.text(row, 1), r.text(row, 2), static_cast<int>(r.integer(row, 3))});
  }
  return out;
}

std::vector<data::SessionInfo> CentreSource::sessions(const std::string& trainee) const {
  const PgResult r = m_connection->exec(
      "listing the sessions",
      sessionSelect() + "WHERE $1 = '' OR t.name = $1 ORDER BY s.started, s.id", {trainee});
  std::vector<data::SessionInfo> out;
  for (int row = 0; row < r.rows(); ++row) out.push_back(readSession(r, row));
  return out;
}

data::SessionInfo CentreSource::session(std::int64_t id) const {
  const PgResult r =
      m_connection->exec("reading session " + std::to_string(id),
                         sessionSelect() + "WHERE s.id = $1::bigint", {std::to_string(id)});
  if (r.rows() == 0) {
    throw LoadError(where(), 0, "there is no session " + std::to_string(id) + " on the server");
  }
  return readSession(r, 0);
}

std::int64_t CentreSource::findSession(const std::string& text) const {
  if (const std::optional<std::int64_t> id = data::sessionNumber(text)) return session(*id).id;
  // Not a uuid at all is the same answer as an unknown one, not the server's syntax error.
  const PgResult r = m_connection->exec(
      "finding session " + text, "SELECT id FROM sessions WHERE uuid::text = lower($1)", {text});
  if (r.rows() == 0) throw LoadError(where(), 0, "there is no session " + text + " on the server");
  return r.integer(0, 0);
}

std::vector<core::ServoSample> CentreSource::samples(std::int64_t session) const {
  // The blocks in binary, unpacked here: the server sends each array as stored (no text to
  // print and parse), in the (tick, tool) order the station uploaded.
  const std::string what = "reading session " + std::to_string(session) + "'s samples";
  const PgResult r = m_connection->execBinary(
      what,
      "SELECT sample_count, " + data::sampleColumnList() +
          " FROM sample_blocks WHERE session_uuid = (SELECT uuid FROM sessions WHERE id = "
          "$1::bigint) ORDER BY block",
      {std::to_string(session)});
  std::vector<std::size_t> counts(static_cast<std::size_t>(r.rows()));
  std::size_t total = 0;
  for (int row = 0; row < r.rows(); ++row) {
    const std::size_t n = sampleBlockCount(r.raw(row, 0), r.isNull(row, 0) ? -1 : r.length(row, 0));
    if (n == 0) {
      throw LoadError(where(), 0, what + ": block " + std::to_string(row) + " has a bad count");
    }
    counts[static_cast<std::size_t>(row)] = n;
    total += n;
  }
  std::vector<core::ServoSample> out(total);
  std::array<const char*, data::kSampleFieldCount> arrays{};
  std::array<int, data::kSampleFieldCount> lengths{};
  std::size_t first = 0;
  for (int row = 0; row < r.rows(); ++row) {
    for (int k = 0; k < data::kSampleFieldCount; ++k) {
      arrays[k] = r.raw(row, k + 1);
      lengths[k] = r.length(row, k + 1);
    }
    const std::size_t n = counts[static_cast<std::size_t>(row)];
    if (!readSampleBlock(arrays, lengths, std::span(out).subspan(first, n))) {
      throw LoadError(where(), 0, what + ": block " + std::to_string(row) + " is malformed");
    }
    first += n;
  }
  return out;
}

std::vector<data::SessionEvent> CentreSource::events(std::int64_t session) const {
  const PgResult r =
      m_connection->exec("reading session " + std::to_string(session) + "'s events",
                         "SELECT t_us, kind, detail FROM events WHERE session_uuid = "
                         "(SELECT uuid FROM sessions WHERE id = $1::bigint) ORDER BY t_us, ctid",
                         {std::to_string(session)});
  std::vector<data::SessionEvent> out;
  for (int row = 0; row < r.rows(); ++row) {
    out.push_back({r.integer(row, 0), r.text(row, 1), r.text(row, 2)});
  }
  return out;
}

std::vector<data::Metric> CentreSource::metrics(std::int64_t session) const {
  const PgResult r =
      m_connection->exec("reading session " + std::to_string(session) + "'s metrics",
                         "SELECT name, value, unit FROM metrics WHERE session_uuid = "
                         "(SELECT uuid FROM sessions WHERE id = $1::bigint) ORDER BY ctid",
                         {std::to_string(session)});
  std::vector<data::Metric> out;
  for (int row = 0; row < r.rows(); ++row) {
    out.push_back({r.text(row, 0), r.real(row, 1), r.text(row, 2)});
  }
  return out;
}

std::string CentreSource::breakdown(std::int64_t session) const {
  const PgResult r =
      m_connection->exec("reading session " + std::to_string(session) + "'s breakdown",
                         "SELECT coalesce(breakdown::text, '') FROM sessions WHERE id = $1::bigint",
                         {std::to_string(session)});
  return r.rows() > 0 ? r.text(0, 0) : std::string();
}

void CentreSource::writeScore(std::int64_t session, std::span<const data::Metric> metrics,
                              double score, const std::string& breakdownJson) {
  const PgConnection& pg = *m_connection;
  const std::string what = "scoring session " + std::to_string(session);
  const std::string id = std::to_string(session);
  pg.exec(what, "BEGIN");
  try {
    const PgResult updated =
        pg.exec(what,
                "UPDATE sessions SET score = $2::double precision, breakdown = $3::jsonb, "
                "scored_at = now() WHERE id = $1::bigint RETURNING uuid::text",
                {id, pgNumber(score), breakdownJson.empty() ? std::string("null") : breakdownJson});
    if (updated.rows() == 0) {
      throw LoadError(where(), 0, "there is no session " + id + " on the server");
    }
    const std::string uuid = updated.text(0, 0);
    pg.exec(what, "DELETE FROM metrics WHERE session_uuid = $1::uuid", {uuid});
    for (const data::Metric& m : metrics) {
      pg.exec(what,
              "INSERT INTO metrics (session_uuid, name, value, unit) VALUES ($1::uuid, $2, "
              "$3::double precision, $4)",
              {uuid, m.name,
               std::isnan(m.value) ? std::nullopt : std::optional<std::string>(pgNumber(m.value)),
               m.unit});
    }
    pg.exec(what, "COMMIT");
  } catch (...) {
    if (PQtransactionStatus(pg.get()) != PQTRANS_IDLE) PgResult(PQexec(pg.get(), "ROLLBACK"));
    throw;
  }
}

}  // namespace palpa::centre
