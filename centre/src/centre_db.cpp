#include <libpq-fe.h>

#include <memory>
#include <pqxx/pqxx>
#include <string>

#include "palpa/centre/centre_schema.h"
#include "palpa/core/load_error.h"

namespace palpa::centre {

namespace {

// Removes `key=value` from a URL's query ("?a=1&password=x&b=2") or a key=value string.
std::string withoutParameter(std::string text, const std::string& key, bool isUrl) {
  for (std::size_t at = 0; (at = text.find(key + "=", at)) != std::string::npos;) {
    const bool starts = at == 0 || (isUrl ? text[at - 1] == '?' || text[at - 1] == '&'
                                          : text[at - 1] == ' ' || text[at - 1] == '\t');
    if (!starts) {
      at += key.size();
      continue;
    }
    std::size_t end = at + key.size() + 1;
    if (isUrl) {
      end = text.find('&', end);
    } else if (end < text.size() && text[end] == '\'') {
      // A quoted value: up to the closing quote, past backslash escapes.
      for (++end; end < text.size() && text[end] != '\''; ++end) {
        if (text[end] == '\\') ++end;
      }
      end = end < text.size() ? text.find_first_of(" \t", end) : std::string::npos;
    } else {
      end = text.find_first_of(" \t", end);
    }
    if (end != std::string::npos) ++end;  // the separator after it
    text.erase(at, end == std::string::npos ? std::string::npos : end - at);
    while (!text.empty() && (text.back() == '&' || text.back() == '?' || text.back() == ' ')) {
      text.pop_back();
    }
  }
  return text;
}

bool hasPassword(const std::string& url) {
  char* error = nullptr;
  PQconninfoOption* options = PQconninfoParse(url.c_str(), &error);
  if (options == nullptr) {
    PQfreemem(error);
    return false;  // not parseable: the connection attempt will say why
  }
  bool found = false;
  for (PQconninfoOption* o = options; o->keyword != nullptr; ++o) {
    if (std::string(o->keyword) == "password" && o->val != nullptr && *o->val != '\0') {
      found = true;
    }
  }
  PQconninfoFree(options);
  return found;
}

}  // namespace

std::string oneLine(const std::string& text) {
  std::string line;
  for (const char c : text) {
    const bool space = c == '\n' || c == '\t' || c == ' ' || c == '\r';
    if (space && (line.empty() || line.back() == ' ')) continue;
    line += space ? ' ' : c;
  }
  while (!line.empty() && line.back() == ' ') line.pop_back();
  return line;
}

std::string redactedUrl(const std::string& url) {
  const std::size_t scheme = url.find("://");
  if (scheme == std::string::npos) return withoutParameter(url, "password", false);
  std::string text = url;
  // userinfo ends at the authority's '@'; the authority ends at the path or the query.
  const std::size_t authority = scheme + 3;
  const std::size_t authorityEnd = text.find_first_of("/?", authority);
  const std::size_t at =
      text.rfind('@', authorityEnd == std::string::npos ? text.size() - 1 : authorityEnd - 1);
  if (at != std::string::npos && at >= authority) {
    const std::size_t colon = text.find(':', authority);
    if (colon != std::string::npos && colon < at) text.erase(colon, at - colon);
  }
  return withoutParameter(text, "password", true);
}

struct CentreDb::Connection {
  explicit Connection(const std::string& url) : connection(url) {}
  pqxx::connection connection;
};

CentreDb::CentreDb(const std::string& url) : m_url(redactedUrl(url)) {
  if (hasPassword(url)) {
    throw LoadError(m_url, 0,
                    "the connection string holds a password; give it through ~/.pgpass, "
                    "PGPASSFILE or PGPASSWORD instead");
  }
  try {
    m_connection = std::make_unique<Connection>(url);
  } catch (const std::exception& e) {
    throw LoadError(m_url, 0, "cannot connect to the centre database: " + oneLine(e.what()));
  }
}

CentreDb::~CentreDb() = default;

namespace {

// Every migrator takes this lock first, so two of them (two workers starting together) apply
// each migration once, one after the other.
constexpr const char* kMigrationLock = "SELECT pg_advisory_xact_lock(hashtext('palpa.centre'))";

int readVersion(pqxx::transaction_base& t, const std::string& url) {
  if (!t.exec1("SELECT to_regclass('schema_version') IS NOT NULL")[0].as<bool>()) return 0;
  const pqxx::result rows = t.exec("SELECT version FROM schema_version");
  if (rows.size() != 1) {
    throw LoadError(url, 0,
                    "the schema_version table has " + std::to_string(rows.size()) +
                        " rows, not one: not a palpa centre database, or a damaged one");
  }
  const int version = rows[0][0].as<int>();
  if (version > kCentreSchemaVersion) {
    throw LoadError(url, 0,
                    "the centre database has schema version " + std::to_string(version) +
                        ", newer than this build's " + std::to_string(kCentreSchemaVersion) +
                        ": use a newer palpa");
  }
  if (version < 0) {
    throw LoadError(url, 0,
                    "the centre database has a negative schema version " + std::to_string(version));
  }
  return version;
}

}  // namespace

int CentreDb::schemaVersion() {
  try {
    pqxx::read_transaction t(m_connection->connection);
    return readVersion(t, m_url);
  } catch (const LoadError&) {
    throw;
  } catch (const std::exception& e) {
    throw LoadError(m_url, 0, std::string("reading the schema version: ") + e.what());
  }
}

void CentreDb::migrate() {
  for (;;) {
    int step = 0;
    try {
      pqxx::work t(m_connection->connection);
      t.exec(kMigrationLock);
      // Read under the lock: another process may have migrated since.
      const int version = readVersion(t, m_url);
      if (version == kCentreSchemaVersion) return;  // the transaction is rolled back: no-op
      step = version + 1;
      t.exec(centreMigrationSql(step));
      t.exec("UPDATE schema_version SET version = " + std::to_string(step));
      t.commit();
    } catch (const LoadError&) {
      throw;
    } catch (const std::exception& e) {
      throw LoadError(m_url, 0,
                      (step > 0 ? "migrating the centre schema to version " + std::to_string(step)
                                : std::string("migrating the centre schema")) +
                          ": " + e.what());
    }
  }
}

}  // namespace palpa::centre
