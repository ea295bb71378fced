#include "pg_connection.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "palpa/centre/centre_schema.h"
#include "palpa/core/load_error.h"

namespace palpa::centre {

std::string pgNumber(double v) {
  if (std::isinf(v)) return v > 0 ? "Infinity" : "-Infinity";
  char text[32];
  const std::to_chars_result r = std::to_chars(text, text + sizeof text, v);
  return std::string(text, r.ptr);
}

std::int64_t PgResult::integer(int row, int column) const {
  const char* text = raw(row, column);
  std::int64_t value = 0;
  std::from_chars(text, text + length(row, column), value);
  return value;
}

double PgResult::real(int row, int column) const {
  if (isNull(row, column)) return std::numeric_limits<double>::quiet_NaN();
  const char* text = raw(row, column);
  // PostgreSQL spells the infinities out; from_chars reads "inf" and "nan" only.
  if (std::strcmp(text, "Infinity") == 0) return std::numeric_limits<double>::infinity();
  if (std::strcmp(text, "-Infinity") == 0) return -std::numeric_limits<double>::infinity();
  if (std::strcmp(text, "NaN") == 0) return std::numeric_limits<double>::quiet_NaN();
  double value = 0.0;
  std::from_chars(text, text + length(row, column), value);
  return value;
}

PgConnection::PgConnection(const std::string& url) : m_url(redactedUrl(url)) {
  m_conn = PQconnectdb(url.c_str());
  if (m_conn == nullptr || PQstatus(m_conn) != CONNECTION_OK) {
    const std::string message = m_conn != nullptr ? PQerrorMessage(m_conn) : "out of memory";
    PQfinish(m_conn);
    throw LoadError(m_url, 0, "cannot connect to the centre server: " + oneLine(message));
  }
  // Doubles in their shortest exact form, both ways (PostgreSQL 12 and later).
  exec("setting the float format", "SET extra_float_digits = 1");
}

PgConnection::~PgConnection() {
  PQfinish(m_conn);
}

PgResult PgConnection::exec(const std::string& what, const std::string& sql,
                            const PgParameters& parameters, ExecStatusType expected) const {
  return run(what, sql, parameters, expected, 0);
}

PgResult PgConnection::execBinary(const std::string& what, const std::string& sql,
                                  const PgParameters& parameters) const {
  return run(what, sql, parameters, PGRES_TUPLES_OK, 1);
}

PgResult PgConnection::run(const std::string& what, const std::string& sql,
                           const PgParameters& parameters, ExecStatusType expected,
                           int resultFormat) const {
  std::vector<const char*> values;
  values.reserve(parameters.size());
  for (const std::optional<std::string>& p : parameters) values.push_back(p ? p->c_str() : nullptr);
  PgResult result(PQexecParams(m_conn, sql.c_str(), static_cast<int>(values.size()), nullptr,
                               values.data(), nullptr, nullptr, resultFormat));
  const ExecStatusType status = PQresultStatus(result.get());
  if (status != expected && !(expected == PGRES_COMMAND_OK && status == PGRES_TUPLES_OK)) {
    const char* message = PQresultErrorMessage(result.get());
    throw LoadError(
        m_url, 0,
        what + ": " +
            oneLine(message != nullptr && *message != '\0' ? message : PQerrorMessage(m_conn)));
  }
  return result;
}

}  // namespace palpa::centre
