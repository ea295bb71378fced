#pragma once

// The centre server's sessions, read as a station's are: the listings, the report, the review
// and the rescoring of sessions recorded on any station.
#include <memory>
#include <string>

#include "palpa/data/session_source.h"

namespace palpa::centre {

class PgConnection;

// Over one libpq connection (the password from libpq's own means). Ids are the centre's own
// session numbers (sessions.id), which listings print; findSession also takes a uuid.
// Times read back as the stations wrote them (UTC, ISO 8601, milliseconds), samples bit for
// bit. Throws LoadError naming the server's URL without password.
class CentreSource final : public data::SessionSource {
 public:
  explicit CentreSource(const std::string& url);
  ~CentreSource() override;

  const std::string& where() const noexcept override;
  std::vector<data::TraineeInfo> trainees() const override;
  std::vector<data::SessionInfo> sessions(const std::string& trainee = {}) const override;
  data::SessionInfo session(std::int64_t id) const override;
  std::int64_t findSession(const std::string& text) const override;
  std::vector<core::ServoSample> samples(std::int64_t session) const override;
  std::vector<data::SessionEvent> events(std::int64_t session) const override;
  std::vector<data::Metric> metrics(std::int64_t session) const override;
  std::string breakdown(std::int64_t session) const override;
  void writeScore(std::int64_t session, std::span<const data::Metric> metrics, double score,
                  const std::string& breakdownJson) override;

 private:
  std::unique_ptr<PgConnection> m_connection;
};

}  // namespace palpa::centre
