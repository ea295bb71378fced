#pragma once

// The centre's scoring queue: workers on several machines (`palpa score --all --server URL
// --worker`) take the uploaded sessions nobody has scored yet, one at a time, under a lease.
// A worker that dies mid-score loses its claim when the lease runs out, and another takes the
// session; a worker whose lease ran out and was taken over writes nothing when it finishes.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "palpa/data/session_store.h"

namespace palpa::centre {

// A session a worker holds the lease on: what it needs to fetch and score it.
struct Claim {
  std::string uuid;
  std::int64_t id = 0;           // the centre's short number (sessions.id)
  std::int64_t sampleCount = 0;  // as uploaded, to size the read or report progress
};

// One libpq connection to the centre database for one worker. The password comes from
// libpq's own means (~/.pgpass, PGPASSFILE, PGPASSWORD), as for CentreDb. Every call is one
// short transaction of its own, so nothing is held between calls but the lease itself; a
// connection lost between calls (the server restarted) is opened again on the next call.
// Throws palpa::LoadError naming the server's URL without password and what failed.
// The login needs palpa_worker's grants (or the owner's). Not for use by two threads at once:
// give each thread its own queue.
class ScoringQueue {
 public:
  // `workerName` is what claimed_by records: it must differ between the workers running at the
  // same time (e.g. host:pid), or two of them would hold each other's claims. `lease_s`: how
  // long a claim lasts without renew(), in s; longer than a scoring takes, short enough that a
  // dead worker's session is not left waiting long.
  ScoringQueue(const std::string& url, std::string workerName, double lease_s);
  ~ScoringQueue();
  ScoringQueue(const ScoringQueue&) = delete;
  ScoringQueue& operator=(const ScoringQueue&) = delete;

  // Claims the oldest (by start) finished (completed or interrupted), unscored session whose
  // claim is absent or expired, for lease_s from now; nullopt when there is none. Rows another
  // worker is claiming at the same moment are skipped, not waited for: no two workers ever
  // hold the same live claim.
  std::optional<Claim> claimNext();

  // Extends this worker's claim on `uuid` to lease_s from now; false if it no longer holds it
  // (its lease expired and another worker claimed it, or it was finished or released).
  bool renew(const std::string& uuid);

  // Writes the score (0..100), its breakdown (JSON text), scored_at = now() and the metrics
  // (replacing the session's metrics rows), and clears the claim, all in one transaction, if
  // this worker still holds the claim; false, writing nothing, if it lost it.
  bool finish(const std::string& uuid, double score, const std::string& breakdownJson,
              std::span<const data::Metric> metrics);

  // Gives the claim back unscored (the scoring failed). The session may be claimed again after
  // retryAfter_s (s; 0: at once), so that a session whose scoring always fails does not keep
  // the workers busy. Nothing happens if this worker no longer holds the claim.
  void release(const std::string& uuid, double retryAfter_s = 0.0);

  const std::string& workerName() const { return m_workerName; }
  double lease_s() const { return m_lease_s; }
  // The URL, without password.
  const std::string& url() const { return m_url; }

 private:
  struct Connection;
  // The connection, opened again first if it was lost; throws when it cannot be.
  Connection& connection(const std::string& what);

  std::string m_url;
  std::string m_workerName;
  double m_lease_s;
  std::string m_leaseText;  // lease_s as a query parameter, in its shortest exact form
  std::unique_ptr<Connection> m_connection;
};

}  // namespace palpa::centre
