#pragma once

// Sending one station session to the centre server: everything about it in one transaction,
// its samples by COPY, so that the server has it whole or not at all.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "palpa/core/servo_sample.h"
#include "palpa/data/session_store.h"

namespace palpa::centre {

class PgConnection;

// A session as the station recorded it: what the server stores of it.
struct SessionUpload {
  data::SessionInfo info;  // its uuid, station, trainee, organ and scenario snapshots, ...
  std::vector<core::ServoSample> samples;
  std::vector<data::SessionEvent> events;
  std::vector<data::Metric> metrics;
  std::string breakdownJson;  // empty if unscored
};

enum class UploadStatus {
  Sent,          // this call stored it
  AlreadyThere,  // the server had it (another sync's, maybe one running at the same time)
};

// One libpq connection for uploads. The password comes from libpq's own means (~/.pgpass,
// PGPASSFILE, PGPASSWORD), as for CentreDb. Throws palpa::LoadError naming the server's URL
// without password and what failed; a failed upload is rolled back whole.
class SessionUploader {
 public:
  explicit SessionUploader(const std::string& url);
  ~SessionUploader();
  SessionUploader(const SessionUploader&) = delete;
  SessionUploader& operator=(const SessionUploader&) = delete;

  bool has(const std::string& uuid);
  UploadStatus upload(const SessionUpload& session);

 private:
  std::unique_ptr<PgConnection> m_connection;
};

// The COPY text format's escaping of one field: backslash, tab, newline and carriage return.
void appendCopyText(std::string& out, const std::string& text);
// A uuid's 16 bytes from its 36-character text; false if it is not one.
bool parseUuid(const std::string& text, std::array<unsigned char, 16>& out);
// One sample's row of a binary COPY (the session's uuid, then kSampleFields' columns, each
// big-endian), appended to `out`: integers and doubles bit for bit, NaN as NULL, as the
// station stores it.
void appendSampleRow(std::string& out, const std::array<unsigned char, 16>& uuid,
                     const core::ServoSample& s);

}  // namespace palpa::centre
