#include "palpa/centre/session_upload.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <optional>

#include "palpa/centre/centre_schema.h"
#include "palpa/centre/sample_block.h"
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
  out += std::isnan(v) ? std::string("\\N") : pgNumber(v);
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

bool parseUuid(const std::string& text, std::array<unsigned char, 16>& out) {
  if (text.size() != 36) return false;
  int n = 0;
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = text[k];
    if (k == 8 || k == 13 || k == 18 || k == 23) {
      if (c != '-') return false;
      continue;
    }
    const int digit = c >= '0' && c <= '9'   ? c - '0'
                      : c >= 'a' && c <= 'f' ? c - 'a' + 10
                      : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                             : -1;
    if (digit < 0) return false;
    if (n % 2 == 0) {
      out[n / 2] = static_cast<unsigned char>(digit << 4);
    } else {
      out[n / 2] = static_cast<unsigned char>(out[n / 2] | digit);
    }
    ++n;
  }
  return n == 32;
}

SampleFeed feedOf(std::span<const core::ServoSample> samples) {
  return [samples](const SampleTake& take) {
    for (std::size_t first = 0; first < samples.size(); first += kSamplesPerBlock) {
      take(samples.subspan(first, std::min<std::size_t>(kSamplesPerBlock, samples.size() - first)));
    }
  };
}

namespace {

std::optional<std::string> orNull(const std::string& text) {
  if (text.empty()) return std::nullopt;
  return text;
}

// Sends `text` as COPY data in pieces, keeping nothing of it.
void putCopyData(const PgConnection& pg, const std::string& what, const std::string& text) {
  if (text.empty()) return;
  if (PQputCopyData(pg.get(), text.data(), static_cast<int>(text.size())) != 1) {
    throw LoadError(pg.url(), 0, what + ": " + oneLine(PQerrorMessage(pg.get())));
  }
}

// COPY table (columns) FROM STDIN, with the rows `fill` appends to its buffer in pieces.
template <class Fill>
void copyRows(const PgConnection& pg, const std::string& session, const std::string& table,
              const std::string& columns, const std::string& format, Fill&& fill) {
  const std::string what = session + ": copying its " + table;
  pg.exec(what, "COPY " + table + " (" + columns + ") FROM STDIN" + format, {}, PGRES_COPY_IN);
  std::string buffer;
  buffer.reserve(kCopyChunkBytes + 4096);
  fill(buffer, [&] {
    if (buffer.size() < kCopyChunkBytes) return;
    putCopyData(pg, what, buffer);
    buffer.clear();
  });
  putCopyData(pg, what, buffer);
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

namespace {

// `text` as an SQL string literal's contents: each quote doubled.
std::string sqlQuoted(const std::string& text) {
  std::string out;
  for (const char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out;
}

}  // namespace

void SessionUploader::checkStation(const std::string& stationId) {
  const PgResult r =
      m_connection->exec("checking which station this login uploads as",
                         "SELECT row_security_active('sessions'), current_user, "
                         "(SELECT station_id FROM station_logins WHERE login = current_user), "
                         "pg_has_role(current_user, 'palpa_station', 'MEMBER')",
                         {}, PGRES_TUPLES_OK);
  if (r.text(0, 0) != "t") return;  // not under the policies: the owner
  const std::string login = r.text(0, 1);
  if (r.text(0, 3) != "t") {
    throw LoadError(m_connection->url(), 0,
                    "login " + login +
                        " is not a station's (not in palpa_station): it may not upload sessions");
  }
  if (r.isNull(0, 2)) {
    throw LoadError(m_connection->url(), 0,
                    "login " + login + " uploads as no station: as the database's owner, run " +
                        "INSERT INTO stations (id) VALUES ('" + sqlQuoted(stationId) +
                        "') ON CONFLICT DO NOTHING; INSERT INTO station_logins (login, " +
                        "station_id) VALUES ('" + sqlQuoted(login) + "', '" + sqlQuoted(stationId) +
                        "')");
  }
  if (r.text(0, 2) != stationId) {
    throw LoadError(m_connection->url(), 0,
                    "login " + login + " uploads as station " + r.text(0, 2) +
                        ", and this database is station " + stationId +
                        "'s: each station needs a login of its own");
  }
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
         orNull(s.ended), s.status, std::to_string(session.sampleCount),
         s.score ? std::optional<std::string>(pgNumber(*s.score)) : std::nullopt,
         orNull(session.breakdownJson)},
        PGRES_TUPLES_OK);
    if (inserted.rows() == 0) {
      pg.exec(what, "ROLLBACK");
      return UploadStatus::AlreadyThere;
    }
    // The samples in binary: the server takes doubles as they are, with no parsing.
    std::array<unsigned char, 16> uuid{};
    if (!parseUuid(s.uuid, uuid)) throw LoadError(pg.url(), 0, what + ": not a uuid");
    copyRows(pg, what, "sample_blocks",
             "session_uuid, block, sample_count, " + data::sampleColumnList(),
             " WITH (FORMAT binary)", [&](std::string& out, auto&& flush) {
               // The signature, no flags, no header extension.
               out.append("PGCOPY\n\377\r\n\0\0\0\0\0\0\0\0\0", 19);
               // Blocks of kSamplesPerBlock as the feed gives them; pieces of other sizes
               // gathered into `pending` first.
               SampleBlockScratch scratch;
               std::vector<core::ServoSample> pending;
               int block = 0;
               std::uint64_t sent = 0;
               const auto send = [&](std::span<const core::ServoSample> samples) {
                 appendSampleBlock(out, uuid, block++, samples, scratch);
                 sent += samples.size();
                 flush();
               };
               if (!session.samples) throw LoadError(pg.url(), 0, what + ": no samples given");
               session.samples([&](std::span<const core::ServoSample> piece) {
                 if (pending.empty() && piece.size() == kSamplesPerBlock) {
                   send(piece);
                   return;
                 }
                 while (!piece.empty()) {
                   const std::size_t n = std::min(piece.size(), kSamplesPerBlock - pending.size());
                   pending.insert(pending.end(), piece.begin(), piece.begin() + n);
                   piece = piece.subspan(n);
                   if (pending.size() == kSamplesPerBlock) {
                     send(pending);
                     pending.clear();
                   }
                 }
               });
               if (!pending.empty()) send(pending);
               if (sent != session.sampleCount) {
                 throw LoadError(pg.url(), 0,
                                 what + ": " + std::to_string(sent) + " samples read, not the " +
                                     std::to_string(session.sampleCount) + " the session counts");
               }
               out.append("\377\377", 2);  // the trailer: a field count of -1
             });
    copyRows(pg, what, "events", "session_uuid, t_us, kind, detail", "",
             [&](std::string& out, auto&& flush) {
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
    copyRows(pg, what, "metrics", "session_uuid, name, value, unit", "",
             [&](std::string& out, auto&& flush) {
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
