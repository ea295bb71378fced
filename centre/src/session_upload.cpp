#include "palpa/centre/session_upload.h"

#include <charconv>
#include <cmath>
#include <optional>

#include "palpa/centre/centre_schema.h"
#include "palpa/core/load_error.h"
#include "palpa/data/sample_fields.h"
#include "pg_connection.h"

namespace palpa::centre {

namespace {

// COPY data goes out in pieces of about this many bytes: large enough that libpq's per-call
// cost vanishes, small enough to stay in cache.
constexpr std::size_t kCopyChunkBytes = 256 * 1024;

void appendNumber(std::string& out, std::int64_t v) {
  char text[24];
  const std::to_chars_result r = std::to_chars(text, text + sizeof text, v);
  out.append(text, r.ptr);
}

void appendNumber(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "\\N";
  } else if (std::isinf(v)) {
    out += v > 0 ? "Infinity" : "-Infinity";
  } else {
    char text[32];
    const std::to_chars_result r = std::to_chars(text, text + sizeof text, v);
    out.append(text, r.ptr);
  }
}

std::string numberText(double v) {
  std::string text;
  appendNumber(text, v);
  return text;
}

}  // namespace

void appendCopyText(std::string& out, const std::string& text) {
  for (const char c : text) {
    switch (c) {
      case '\\':
        out += "\\\\";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        out += c;
    }
  }
}

void appendSampleLine(std::string& out, const std::string& uuid, const core::ServoSample& s) {
  out += uuid;
  data::visitSample(s, [&](int, auto value) {
    out += '\t';
    appendNumber(out, value);
  });
  out += '\n';
}

namespace {

std::optional<std::string> orNull(const std::string& text) {
  if (text.empty()) return std::nullopt;
  return text;
}

// Sends `text` as COPY data in pieces, keeping nothing of it.
void putCopyData(const PgConnection& pg, const std::string& text) {
  if (text.empty()) return;
  if (PQputCopyData(pg.get(), text.data(), static_cast<int>(text.size())) != 1) {
    throw LoadError(pg.url(), 0, "sending COPY data: " + oneLine(PQerrorMessage(pg.get())));
  }
}

// COPY table (columns) FROM STDIN, with the rows `fill` appends to its buffer in pieces.
template <class Fill>
void copyRows(const PgConnection& pg, const std::string& table, const std::string& columns,
              Fill&& fill) {
  const std::string what = "copying the session's " + table;
  pg.exec(what, "COPY " + table + " (" + columns + ") FROM STDIN", {}, PGRES_COPY_IN);
  std::string buffer;
  buffer.reserve(kCopyChunkBytes + 4096);
  fill(buffer, [&] {
    if (buffer.size() < kCopyChunkBytes) return;
    putCopyData(pg, buffer);
    buffer.clear();
  });
  putCopyData(pg, buffer);
  if (PQputCopyEnd(pg.get(), nullptr) != 1) {
    throw LoadError(pg.url(), 0, what + ": " + oneLine(PQerrorMessage(pg.get())));
  }
  const PgResult end(PQgetResult(pg.get()));
  if (PQresultStatus(end.get()) != PGRES_COMMAND_OK) {
    throw LoadError(pg.url(), 0, what + ": " + oneLine(PQresultErrorMessage(end.get())));
  }
  while (PGresult* more = PQgetResult(pg.get())) PQclear(more);
}

}  // namespace

SessionUploader::SessionUploader(const std::string& url)
    : m_connection(std::make_unique<PgConnection>(url)) {}

SessionUploader::~SessionUploader() = default;

bool SessionUploader::has(const std::string& uuid) {
  return m_connection
             ->exec("looking up session " + uuid, "SELECT 1 FROM sessions WHERE uuid = $1::uuid",
                    {uuid}, PGRES_TUPLES_OK)
             .rows() > 0;
}

UploadStatus SessionUploader::upload(const SessionUpload& session) {
  const PgConnection& pg = *m_connection;
  const data::SessionInfo& s = session.info;
  const std::string what = "sending session " + s.uuid;
  pg.exec(what, "BEGIN");
  try {
    pg.exec(what, "INSERT INTO stations (id) VALUES ($1) ON CONFLICT DO NOTHING", {s.station});
    pg.exec(what, "INSERT INTO trainees (name) VALUES ($1) ON CONFLICT DO NOTHING", {s.trainee});
    const PgResult inserted = pg.exec(
        what,
        "INSERT INTO sessions (uuid, station_id, trainee_id, organ_name, organ_parameters, "
        "scenario_name, scenario_definition, device, app_version, parameters, started, ended, "
        "status, sample_count, score, breakdown) SELECT $1::uuid, $2, t.id, $4, $5::jsonb, $6, "
        "$7::jsonb, $8, $9, $10::jsonb, $11::timestamptz, $12::timestamptz, $13, $14::bigint, "
        "$15::double precision, $16::jsonb FROM trainees t WHERE t.name = $3 "
        "ON CONFLICT (uuid) DO NOTHING RETURNING uuid",
        {s.uuid, s.station, s.trainee, s.organ, orNull(s.organJson), orNull(s.scenario),
         orNull(s.scenarioJson), s.device, s.appVersion,
         s.parametersJson.empty() ? std::string("{}") : s.parametersJson, s.started,
         orNull(s.ended), s.status, std::to_string(session.samples.size()),
         s.score ? std::optional<std::string>(numberText(*s.score)) : std::nullopt,
         orNull(session.breakdownJson)},
        PGRES_TUPLES_OK);
    if (inserted.rows() == 0) {
      pg.exec(what, "ROLLBACK");
      return UploadStatus::AlreadyThere;
    }
    copyRows(pg, "samples", "session_uuid, " + data::sampleColumnList(),
             [&](std::string& out, auto&& flush) {
               for (const core::ServoSample& sample : session.samples) {
                 appendSampleLine(out, s.uuid, sample);
                 flush();
               }
             });
    copyRows(pg, "events", "session_uuid, t_us, kind, detail", [&](std::string& out, auto&& flush) {
      for (const data::SessionEvent& e : session.events) {
        out += s.uuid;
        out += '\t';
        appendNumber(out, e.t_us);
        out += '\t';
        appendCopyText(out, e.kind);
        out += '\t';
        appendCopyText(out, e.detail);
        out += '\n';
        flush();
      }
    });
    copyRows(pg, "metrics", "session_uuid, name, value, unit", [&](std::string& out, auto&& flush) {
      for (const data::Metric& m : session.metrics) {
        out += s.uuid;
        out += '\t';
        appendCopyText(out, m.name);
        out += '\t';
        appendNumber(out, m.value);
        out += '\t';
        appendCopyText(out, m.unit);
        out += '\n';
        flush();
      }
    });
    pg.exec(what, "COMMIT");
  } catch (...) {
    // The transaction, if still open, goes whole: nothing of the session stays.
    if (PQtransactionStatus(pg.get()) != PQTRANS_IDLE) PgResult(PQexec(pg.get(), "ROLLBACK"));
    throw;
  }
  return UploadStatus::Sent;
}

}  // namespace palpa::centre
