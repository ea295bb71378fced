#include "palpa/data/session_store.h"

#include <pwd.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <optional>

#include "palpa/core/load_error.h"
#include "palpa/data/sample_fields.h"
#include "process_identity.h"
#include "sample_spill.h"
#include "schema.h"
#include "sqlite_db.h"
#include "sqlite_statement.h"

namespace palpa::data {
namespace {

// How long a statement waits for another connection's write transaction. The recorder's
// transactions last milliseconds; a scoring or migration transaction a little longer.
constexpr int kBusyTimeout_ms = 5000;
// SQLite's own default page cap (SQLITE_MAX_PAGE_COUNT in 3.40: 4 TiB at 4 KiB pages), to
// lift a test's cap.
constexpr std::int64_t kUncappedPages = 1073741823;

// UTC, ISO 8601 with milliseconds: sorts as text in time order.
std::string nowUtc() {
  const std::chrono::system_clock::time_point now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const long long ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[64];
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03lldZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec, ms);
  return text;
}

// The database's folder, created if missing; returns the path for the connection to open.
const std::string& withFolder(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && path != ":memory:") {
    std::error_code error;
    std::filesystem::create_directories(parent, error);
    if (error) {
      throw LoadError(path, 0,
                      "cannot create the folder " + parent.string() + ": " + error.message());
    }
  }
  return path;
}

// Parameter 1 is the session, the sample's columns follow from 2 in kSampleFields' order.
void bindSample(SqliteStatement& insert, std::int64_t session, const core::ServoSample& s) {
  insert.bind(1, session);
  visitSample(s, [&](int k, auto value) { insert.bind(k + 2, value); });
}

// The columns in kSampleFields' order, from column 0.
core::ServoSample readSample(const SqliteStatement& row) {
  core::ServoSample s;
  assignSample(
      s, [&](int k) { return row.columnInt(k); }, [&](int k) { return row.columnDouble(k); });
  return s;
}

std::int64_t findOrCreateTrainee(SqliteDb& db, const std::string& name) {
  SqliteStatement insert(
      db, "INSERT INTO trainees (name, created) VALUES (?1, ?2) ON CONFLICT (name) DO NOTHING");
  insert.bind(1, name).bind(2, nowUtc()).step();
  SqliteStatement find(db, "SELECT id FROM trainees WHERE name = ?1");
  find.bind(1, name);
  if (!find.step()) throw LoadError(db.path(), 0, "trainee '" + name + "' was not stored");
  return find.columnInt(0);
}

// Organs and scenarios are immutable snapshots: the same name and JSON reuse the row, anything
// else is a new row, so a session always points at what it was run with.
std::int64_t findOrCreateSnapshot(SqliteDb& db, const char* findSql, const char* insertSql,
                                  const std::string& name, const std::string& json) {
  SqliteStatement find(db, findSql);
  find.bind(1, name).bind(2, json);
  if (find.step()) return find.columnInt(0);
  SqliteStatement insert(db, insertSql);
  insert.bind(1, name).bind(2, json).step();
  return db.lastInsertId();
}

// Sessions left "running" whose recording process is gone (see process_identity.h); a session
// a live process is still recording, in this process or another, is left alone. The update
// re-checks the status, so a session ended meanwhile keeps its status.
int markDeadSessions(SqliteDb& db) {
  std::vector<std::int64_t> dead;
  {
    SqliteStatement running(
        db, "SELECT id, owner_pid, owner_start, owner_boot FROM sessions WHERE status = 'running'");
    while (running.step()) {
      ProcessIdentity owner;
      owner.pid = running.isNull(1) ? 0 : running.columnInt(1);  // 0: recorded by version 1
      if (!running.isNull(2)) owner.startTicks = running.columnInt(2);
      owner.bootId = running.columnText(3);
      if (!processMayBeAlive(owner)) dead.push_back(running.columnInt(0));
    }
  }
  if (dead.empty()) return 0;  // no write lock needed, e.g. listing beside a live recording
  SqliteTransaction transaction(db, "marking interrupted sessions");
  SqliteStatement mark(db,
                       "UPDATE sessions SET status = 'interrupted', ended = ?1 "
                       "WHERE id = ?2 AND status = 'running'");
  const std::string now = nowUtc();
  int marked = 0;
  for (const std::int64_t id : dead) {
    mark.bind(1, now).bind(2, id).step();
    marked += db.changes();
    mark.reset();
  }
  transaction.commit();
  return marked;
}

}  // namespace

struct SessionStore::Impl {
  explicit Impl(const std::string& path)
      : db(withFolder(path), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE) {
    sqlite3_busy_timeout(db.handle(), kBusyTimeout_ms);
    // WAL: readers never block the recorder. synchronous=NORMAL: in WAL mode a process crash
    // loses no committed transaction; only a power cut may lose the last ones.
    db.exec("PRAGMA journal_mode = WAL", "setting WAL mode");
    db.exec("PRAGMA synchronous = NORMAL", "setting synchronous mode");
    db.exec("PRAGMA foreign_keys = ON", "enabling foreign keys");
    migrateSchema(db);
    interrupted = markDeadSessions(db);
  }

  SqliteStatement& insertSample() {
    if (!m_insertSample) {
      std::string values = "?1";
      for (int k = 0; k < kSampleFieldCount; ++k) values += ", ?" + std::to_string(k + 2);
      m_insertSample.emplace(db, "INSERT INTO samples (session_id, " + sampleColumnList() +
                                     ") VALUES (" + values + ")");
    }
    return *m_insertSample;
  }

  SqliteStatement& insertEvent() {
    if (!m_insertEvent) {
      m_insertEvent.emplace(
          db, "INSERT INTO events (session_id, t_us, kind, detail) VALUES (?1, ?2, ?3, ?4)");
    }
    return *m_insertEvent;
  }

  [[noreturn]] void noSession(std::int64_t id) const {
    throw LoadError(db.path(), 0, "there is no session " + std::to_string(id));
  }

  SqliteDb db;
  int interrupted = 0;
  std::uint64_t spillMerged = 0;
  std::string spillError;

 private:
  // Prepared once per connection; declared after db, so they are finalized before it closes.
  std::optional<SqliteStatement> m_insertSample;
  std::optional<SqliteStatement> m_insertEvent;
};

int SessionStore::schemaVersion() {
  return kSchemaVersion;
}

std::string SessionStore::defaultPath() {
  // The XDG base directory spec: a relative XDG_DATA_HOME is invalid and ignored.
  const char* xdg = std::getenv("XDG_DATA_HOME");
  if (xdg != nullptr && xdg[0] == '/') return std::string(xdg) + "/palpa/palpa.db";
  std::string home;
  if (const char* env = std::getenv("HOME"); env != nullptr && env[0] != '\0') {
    home = env;
  } else if (const passwd* user = getpwuid(getuid()); user != nullptr && user->pw_dir != nullptr) {
    home = user->pw_dir;
  } else {
    home = ".";
  }
  return home + "/.local/share/palpa/palpa.db";
}

SessionStore::SessionStore(const std::string& path) : m_impl(std::make_unique<Impl>(path)) {
  // After the dead sessions are marked, through this object's own appendBatch.
  m_impl->spillMerged = mergeLeftoverSpills(*this, m_impl->spillError);
}

SessionStore::~SessionStore() = default;

const std::string& SessionStore::path() const noexcept {
  return m_impl->db.path();
}

std::string SessionStore::stationId() const {
  SqliteStatement query(m_impl->db, "SELECT id FROM station");
  return query.step() ? query.columnText(0) : std::string();
}

int SessionStore::interruptedAtOpen() const noexcept {
  return m_impl->interrupted;
}

std::uint64_t SessionStore::spilledSamplesMergedAtOpen() const noexcept {
  return m_impl->spillMerged;
}

const std::string& SessionStore::spillErrorAtOpen() const noexcept {
  return m_impl->spillError;
}

std::int64_t SessionStore::trainee(const std::string& name) {
  SqliteTransaction transaction(m_impl->db, "adding trainee '" + name + "'");
  const std::int64_t id = findOrCreateTrainee(m_impl->db, name);
  transaction.commit();
  return id;
}

std::int64_t SessionStore::beginSession(const SessionStart& start) {
  SqliteDb& db = m_impl->db;
  SqliteTransaction transaction(db, "beginning a session");
  const std::int64_t trainee = findOrCreateTrainee(db, start.trainee);
  const std::int64_t organ = findOrCreateSnapshot(
      db, "SELECT id FROM organs WHERE name = ?1 AND parameters = ?2 ORDER BY id LIMIT 1",
      "INSERT INTO organs (name, parameters) VALUES (?1, ?2)", start.organ, start.organJson);
  std::optional<std::int64_t> scenario;
  if (!start.scenario.empty()) {
    scenario = findOrCreateSnapshot(
        db, "SELECT id FROM scenarios WHERE name = ?1 AND definition = ?2 ORDER BY id LIMIT 1",
        "INSERT INTO scenarios (name, definition) VALUES (?1, ?2)", start.scenario,
        start.scenarioJson);
  }
  const ProcessIdentity owner = ProcessIdentity::current();
  SqliteStatement insert(db, std::string("INSERT INTO sessions (trainee_id, scenario_id, organ_id, "
                                         "device, app_version, parameters, started, status, "
                                         "owner_pid, owner_start, owner_boot, uuid, station_id) "
                                         "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, 'running', ?8, ?9, "
                                         "?10, ") +
                                 kUuidSql + ", (SELECT id FROM station))");
  insert.bind(1, trainee);
  if (scenario) {
    insert.bind(2, *scenario);
  } else {
    insert.bindNull(2);
  }
  insert.bind(3, organ)
      .bind(4, start.device)
      .bind(5, start.appVersion)
      .bind(6, start.parametersJson)
      .bind(7, nowUtc())
      .bind(8, owner.pid);
  if (owner.startTicks) {
    insert.bind(9, *owner.startTicks);
  } else {
    insert.bindNull(9);
  }
  insert.bind(10, owner.bootId).step();
  const std::int64_t id = db.lastInsertId();
  transaction.commit();
  return id;
}

void SessionStore::appendSamples(std::int64_t session, std::span<const core::ServoSample> samples) {
  appendBatch(session, samples, {});
}

void SessionStore::addEvents(std::int64_t session, std::span<const SessionEvent> events) {
  appendBatch(session, {}, events);
}

void SessionStore::appendBatch(std::int64_t session, std::span<const core::ServoSample> samples,
                               std::span<const SessionEvent> events) {
  if (samples.empty() && events.empty()) return;
  SqliteDb& db = m_impl->db;
  // Any throw below leaves through the transaction's destructor, which rolls back.
  SqliteTransaction transaction(db, "writing samples to session " + std::to_string(session));
  SqliteStatement& insertSample = m_impl->insertSample();
  for (const core::ServoSample& s : samples) {
    bindSample(insertSample, session, s);
    insertSample.step();
    insertSample.reset();
  }
  SqliteStatement& insertEvent = m_impl->insertEvent();
  for (const SessionEvent& e : events) {
    insertEvent.bind(1, session).bind(2, e.t_us).bind(3, e.kind).bind(4, e.detail).step();
    insertEvent.reset();
  }
  if (!samples.empty()) {
    SqliteStatement count(db, "UPDATE sessions SET sample_count = sample_count + ?1 WHERE id = ?2");
    count.bind(1, static_cast<std::int64_t>(samples.size())).bind(2, session).step();
  }
  transaction.commit();
}

void SessionStore::endSession(std::int64_t session, const std::string& status) {
  SqliteStatement end(m_impl->db,
                      "UPDATE sessions SET status = ?1, ended = CASE WHEN ?1 = 'running' THEN "
                      "NULL ELSE ?2 END WHERE id = ?3");
  end.bind(1, status).bind(2, nowUtc()).bind(3, session).step();
  if (m_impl->db.changes() == 0) m_impl->noSession(session);
}

void SessionStore::writeScore(std::int64_t session, std::span<const Metric> metrics, double score,
                              const std::string& breakdownJson) {
  SqliteDb& db = m_impl->db;
  if (!(score >= 0.0 && score <= 100.0)) {
    throw LoadError(db.path(), 0,
                    "score " + std::to_string(score) + " for session " + std::to_string(session) +
                        " is outside 0..100");
  }
  SqliteTransaction transaction(db, "scoring session " + std::to_string(session));
  SqliteStatement update(db, "UPDATE sessions SET score = ?1, breakdown = ?2 WHERE id = ?3");
  update.bind(1, score).bind(2, breakdownJson).bind(3, session).step();
  if (db.changes() == 0) m_impl->noSession(session);
  SqliteStatement clear(db, "DELETE FROM metrics WHERE session_id = ?1");
  clear.bind(1, session).step();
  SqliteStatement insert(
      db, "INSERT INTO metrics (session_id, name, value, unit) VALUES (?1, ?2, ?3, ?4)");
  for (const Metric& m : metrics) {
    insert.bind(1, session).bind(2, m.name).bind(3, m.value).bind(4, m.unit).step();
    insert.reset();
  }
  transaction.commit();
}

std::vector<TraineeInfo> SessionStore::trainees() const {
  SqliteStatement query(
      m_impl->db,
      "SELECT t.id, t.name, t.created, count(s.id) FROM trainees t "
      "LEFT JOIN sessions s ON s.trainee_id = t.id GROUP BY t.id ORDER BY t.name");
  std::vector<TraineeInfo> out;
  while (query.step()) {
    TraineeInfo t;
    t.id = query.columnInt(0);
    t.name = query.columnText(1);
    t.created = query.columnText(2);
    t.sessions = static_cast<int>(query.columnInt(3));
    out.push_back(std::move(t));
  }
  return out;
}

namespace {

constexpr const char* kSessionSelect =
    "SELECT s.id, t.name, coalesce(sc.name, ''), o.name, s.device, s.app_version, s.status, "
    "s.started, coalesce(s.ended, ''), s.sample_count, s.score, coalesce(sc.definition, ''), "
    "o.parameters, s.parameters, s.uuid, s.station_id FROM sessions s "
    "JOIN trainees t ON t.id = s.trainee_id "
    "JOIN organs o ON o.id = s.organ_id LEFT JOIN scenarios sc ON sc.id = s.scenario_id ";

SessionInfo readSession(const SqliteStatement& row) {
  SessionInfo s;
  s.id = row.columnInt(0);
  s.trainee = row.columnText(1);
  s.scenario = row.columnText(2);
  s.organ = row.columnText(3);
  s.device = row.columnText(4);
  s.appVersion = row.columnText(5);
  s.status = row.columnText(6);
  s.started = row.columnText(7);
  s.ended = row.columnText(8);
  s.samples = row.columnInt(9);
  if (!row.isNull(10)) s.score = row.columnDouble(10);
  s.scenarioJson = row.columnText(11);
  s.organJson = row.columnText(12);
  s.parametersJson = row.columnText(13);
  s.uuid = row.columnText(14);
  s.station = row.columnText(15);
  return s;
}

}  // namespace

std::vector<SessionInfo> SessionStore::sessions(const std::string& trainee) const {
  SqliteStatement query(m_impl->db, std::string(kSessionSelect) +
                                        "WHERE ?1 = '' OR t.name = ?1 ORDER BY s.started, s.id");
  query.bind(1, trainee);
  std::vector<SessionInfo> out;
  while (query.step()) out.push_back(readSession(query));
  return out;
}

std::int64_t SessionStore::findSession(const std::string& text) const {
  if (const std::optional<std::int64_t> id = sessionNumber(text)) return session(*id).id;
  SqliteStatement query(m_impl->db, "SELECT id FROM sessions WHERE uuid = lower(?1)");
  query.bind(1, text);
  if (!query.step()) throw LoadError(path(), 0, "there is no session " + text);
  return query.columnInt(0);
}

SessionInfo SessionStore::session(std::int64_t id) const {
  SqliteStatement query(m_impl->db, std::string(kSessionSelect) + "WHERE s.id = ?1");
  query.bind(1, id);
  if (!query.step()) m_impl->noSession(id);
  return readSession(query);
}

std::vector<core::ServoSample> SessionStore::samples(std::int64_t session) const {
  std::vector<core::ServoSample> out;
  forEachSamplePiece(session, 4096, [&](std::span<const core::ServoSample> piece) {
    out.insert(out.end(), piece.begin(), piece.end());
  });
  return out;
}

std::uint64_t SessionStore::forEachSamplePiece(
    std::int64_t session, std::size_t pieceSize,
    const std::function<void(std::span<const core::ServoSample>)>& take) const {
  SqliteStatement query(m_impl->db, "SELECT " + sampleColumnList() +
                                        " FROM samples WHERE session_id = ?1 ORDER BY tick, tool");
  query.bind(1, session);
  std::vector<core::ServoSample> piece;
  piece.reserve(pieceSize);
  std::uint64_t given = 0;
  while (query.step()) {
    piece.push_back(readSample(query));
    if (piece.size() == pieceSize) {
      take(piece);
      given += piece.size();
      piece.clear();
    }
  }
  if (!piece.empty()) take(piece);
  return given + piece.size();
}

std::optional<std::uint64_t> SessionStore::lastTick(std::int64_t session) const {
  SqliteStatement query(m_impl->db, "SELECT max(tick) FROM samples WHERE session_id = ?1");
  query.bind(1, session);
  if (!query.step() || query.isNull(0)) return std::nullopt;
  return static_cast<std::uint64_t>(query.columnInt(0));
}

std::vector<SessionEvent> SessionStore::events(std::int64_t session) const {
  SqliteStatement query(m_impl->db,
                        "SELECT t_us, kind, detail FROM events WHERE session_id = ?1 "
                        "ORDER BY t_us, rowid");
  query.bind(1, session);
  std::vector<SessionEvent> out;
  while (query.step()) {
    out.push_back(SessionEvent{query.columnInt(0), query.columnText(1), query.columnText(2)});
  }
  return out;
}

std::vector<Metric> SessionStore::metrics(std::int64_t session) const {
  SqliteStatement query(
      m_impl->db, "SELECT name, value, unit FROM metrics WHERE session_id = ?1 ORDER BY rowid");
  query.bind(1, session);
  std::vector<Metric> out;
  while (query.step()) {
    out.push_back(Metric{query.columnText(0), query.columnDouble(1), query.columnText(2)});
  }
  return out;
}

std::string SessionStore::breakdown(std::int64_t session) const {
  SqliteStatement query(m_impl->db, "SELECT coalesce(breakdown, '') FROM sessions WHERE id = ?1");
  query.bind(1, session);
  if (!query.step()) m_impl->noSession(session);
  return query.columnText(0);
}

void SessionStore::restrictForTests(std::int64_t maxPages, bool queryOnly) {
  // Integers formatted here, not user text: pragmas take no bound parameters.
  m_impl->db.exec(
      "PRAGMA max_page_count = " + std::to_string(maxPages > 0 ? maxPages : kUncappedPages),
      "capping the database size");
  m_impl->db.exec(std::string("PRAGMA query_only = ") + (queryOnly ? "ON" : "OFF"),
                  "setting query_only");
}

}  // namespace palpa::data
