#pragma once

// Where recorded sessions are read from, and their scores written to: a station's SQLite
// database (SessionStore) or the centre server (centre::CentreSource). The listings, the
// review, the report and the rescoring read through this, so each works on either.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "palpa/core/servo_sample.h"

namespace palpa::data {

struct Metric {
  std::string name;
  double value = 0.0;
  std::string unit;  // "s", "mm", "N", "N*s", "N*mm", "1", "mm/s^3"
};

struct TraineeInfo {
  std::int64_t id = 0;
  std::string name;
  std::string created;  // UTC, ISO 8601
  int sessions = 0;
};

struct SessionInfo {
  std::int64_t id = 0;
  std::string trainee;
  std::string scenario;
  std::string organ;
  std::string device;
  std::string appVersion;
  std::string status;   // "running", "completed", "interrupted", "failed"
  std::string started;  // UTC, ISO 8601
  std::string ended;    // empty while running
  std::int64_t samples = 0;
  std::optional<double> score;  // 0..100 once scored
  std::string scenarioJson;
  std::string organJson;
  std::string parametersJson;
  // The session's global identity: a random UUID, and the id of the station (the database)
  // that recorded it.
  std::string uuid;
  std::string station;
};

struct SessionEvent {
  std::int64_t t_us = 0;
  std::string kind;  // "grasp_start", "grasp_end", "contact_start", "contact_end", "force_limit",
                     // "safety", "error"
  std::string detail;
};

// `text` as a session's id if it is one (digits only, no sign), else nothing: a uuid then.
inline std::optional<std::int64_t> sessionNumber(const std::string& text) {
  if (text.empty() || text.size() > 18) return std::nullopt;
  std::int64_t id = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    id = 10 * id + (c - '0');
  }
  return id;
}

class SessionSource {
 public:
  virtual ~SessionSource() = default;

  // The database file, or the server's URL without its password: for messages.
  virtual const std::string& where() const noexcept = 0;
  virtual std::vector<TraineeInfo> trainees() const = 0;
  virtual std::vector<SessionInfo> sessions(const std::string& trainee = {}) const = 0;  // by start
  virtual SessionInfo session(std::int64_t id) const = 0;  // throws LoadError if there is none
  // The id of the session `text` names, by its id or its uuid; throws LoadError if none.
  virtual std::int64_t findSession(const std::string& text) const = 0;
  virtual std::vector<core::ServoSample> samples(std::int64_t session) const = 0;  // tick order
  virtual std::vector<SessionEvent> events(std::int64_t session) const = 0;
  virtual std::vector<Metric> metrics(std::int64_t session) const = 0;
  virtual std::string breakdown(std::int64_t session) const = 0;  // JSON text, empty if unscored
  // Replaces the session's metrics and score (0..100) with its breakdown (JSON text).
  virtual void writeScore(std::int64_t session, std::span<const Metric> metrics, double score,
                          const std::string& breakdownJson) = 0;
};

}  // namespace palpa::data
