#pragma once

// One libpq connection to the centre server, and its results, for the code in this folder
// (libpq stays private to it).
#include <libpq-fe.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace palpa::centre {

class PgResult {
 public:
  explicit PgResult(PGresult* r) noexcept : m_result(r) {}
  ~PgResult() { PQclear(m_result); }
  PgResult(PgResult&& other) noexcept : m_result(other.m_result) { other.m_result = nullptr; }
  PgResult(const PgResult&) = delete;
  PgResult& operator=(const PgResult&) = delete;
  PgResult& operator=(PgResult&&) = delete;

  int rows() const noexcept { return PQntuples(m_result); }
  bool isNull(int row, int column) const noexcept {
    return PQgetisnull(m_result, row, column) != 0;
  }
  std::string text(int row, int column) const { return PQgetvalue(m_result, row, column); }
  const char* raw(int row, int column) const noexcept { return PQgetvalue(m_result, row, column); }
  int length(int row, int column) const noexcept { return PQgetlength(m_result, row, column); }
  std::int64_t integer(int row, int column) const;
  double real(int row, int column) const;  // NULL: NaN
  PGresult* get() const noexcept { return m_result; }

 private:
  PGresult* m_result;
};

// A finite or infinite double as PostgreSQL reads it back exactly: its shortest exact form,
// or "Infinity" / "-Infinity" (to_chars' "inf" is not PostgreSQL's). Not for NaN.
std::string pgNumber(double v);

// Parameters as text, nullopt for NULL.
using PgParameters = std::vector<std::optional<std::string>>;

class PgConnection {
 public:
  // Throws LoadError naming `url` without password: "cannot connect to the centre server: ...".
  explicit PgConnection(const std::string& url);
  ~PgConnection();
  PgConnection(const PgConnection&) = delete;
  PgConnection& operator=(const PgConnection&) = delete;

  PGconn* get() const noexcept { return m_conn; }
  const std::string& url() const noexcept { return m_url; }  // without password
  // Runs `sql` with its parameters; throws LoadError "<url>: <what>: <server's message>" unless
  // the result is `expected` (PGRES_COMMAND_OK also accepts rows).
  PgResult exec(const std::string& what, const std::string& sql,
                const PgParameters& parameters = {},
                ExecStatusType expected = PGRES_COMMAND_OK) const;
  // As exec, for rows, with their values in PostgreSQL's binary format (big-endian).
  PgResult execBinary(const std::string& what, const std::string& sql,
                      const PgParameters& parameters = {}) const;

 private:
  PgResult run(const std::string& what, const std::string& sql, const PgParameters& parameters,
               ExecStatusType expected, int resultFormat) const;

  PGconn* m_conn = nullptr;
  std::string m_url;
};

}  // namespace palpa::centre
