#pragma once

// Sending one station session to the centre server: everything about it in one transaction,
// its samples by COPY, so that the server has it whole or not at all.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "palpa/core/servo_sample.h"
#include "palpa/data/session_store.h"

namespace palpa::centre {

class PgConnection;

// What a feed hands its pieces of samples to.
using SampleTake = std::function<void(std::span<const core::ServoSample>)>;
// Gives `take` a session's samples in (tick, tool) order, a piece at a time, as it reads
// them (SessionStore::forEachSamplePiece, or samples in memory: feedOf). Pieces of
// kSamplesPerBlock cost the upload no copy.
using SampleFeed = std::function<void(const SampleTake& take)>;

// The samples in memory, as a feed.
SampleFeed feedOf(std::span<const core::ServoSample> samples);

// A session as the station recorded it: what the server stores of it.
struct SessionUpload {
  data::SessionInfo info;         // its uuid, station, trainee, organ and scenario snapshots, ...
  std::uint64_t sampleCount = 0;  // how many `samples` gives: the upload fails unless it is so
  SampleFeed samples;             // read while they are sent, so the two overlap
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
  // Throws LoadError, saying what to do, unless this connection may upload `stationId`'s
  // sessions: a login under the sessions' row-level security (a palpa_station one) must be
  // mapped to that station in station_logins; the owner may upload any station's.
  void checkStation(const std::string& stationId);
  UploadStatus upload(const SessionUpload& session);

 private:
  std::unique_ptr<PgConnection> m_connection;
};

// The COPY text format's escaping of one field: backslash, tab, newline and carriage return.
void appendCopyText(std::string& out, const std::string& text);
// A uuid's 16 bytes from its 36-character text; false if it is not one.
bool parseUuid(const std::string& text, std::array<unsigned char, 16>& out);

}  // namespace palpa::centre
