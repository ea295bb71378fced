#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "palpa/core/servo_sample.h"
#include "palpa/data/session_source.h"

namespace palpa::data {

// What a session is recorded with. The JSON fields are snapshots, stored as text.
struct SessionStart {
  std::string trainee;       // found or created by name
  std::string scenario;      // name; empty for none
  std::string scenarioJson;  // the scenario as run
  std::string organ;         // name
  std::string organJson;     // the organ's parameters as run (material, lattice)
  std::string device;        // e.g. "scripted: PHANToM Premium 1.5 6-DOF"
  std::string appVersion;
  std::string parametersJson;  // anything else the run was given (flags, script path)
};

// The session database (SQLite, WAL, foreign keys on), one connection per object and per
// thread. Opening creates the file and its folder if needed and migrates the schema to the
// current version (PRAGMA user_version); sessions left "running" by a process that died are
// then marked "interrupted", and the samples a recorder spilled beside the database while it
// refused writes (data/src/sample_spill.h) and did not merge before its process ended are
// merged into their sessions. A session records its process as (boot id, pid, start time), so
// a session still being recorded, by this process or another, is never marked; a reused pid
// or a reboot is told apart from the living owner. Every name and text is bound as a
// parameter, never spliced into SQL. Errors throw palpa::LoadError naming the database file
// and SQLite's message. Doubles round-trip bit for bit, except that NaN reads back as a quiet
// NaN and -0.0 as +0.0.
class SessionStore final : public SessionSource {
 public:
  static int schemaVersion();  // the version this build migrates to

  // `$XDG_DATA_HOME/palpa/palpa.db`, else `~/.local/share/palpa/palpa.db`.
  static std::string defaultPath();

  explicit SessionStore(const std::string& path);
  ~SessionStore() override;
  SessionStore(const SessionStore&) = delete;
  SessionStore& operator=(const SessionStore&) = delete;

  const std::string& path() const noexcept;
  const std::string& where() const noexcept override { return path(); }
  // This station's id: a UUID the database drew when it was created (or migrated to version 6).
  std::string stationId() const;
  int interruptedAtOpen() const noexcept;  // sessions this open marked interrupted
  // Samples this open merged from spill files left beside the database, and why a spill that
  // is left could not be merged (empty if none).
  std::uint64_t spilledSamplesMergedAtOpen() const noexcept;
  const std::string& spillErrorAtOpen() const noexcept;

  std::int64_t trainee(const std::string& name);  // find or create
  std::int64_t beginSession(const SessionStart& start);
  // One transaction with a prepared statement. Throws LoadError on failure (disk full,
  // read-only), after rolling back: nothing half-written remains.
  void appendSamples(std::int64_t session, std::span<const core::ServoSample> samples);
  void addEvents(std::int64_t session, std::span<const SessionEvent> events);
  // Samples and events together in one transaction (the recorder's flush); the same failure
  // rules as appendSamples.
  void appendBatch(std::int64_t session, std::span<const core::ServoSample> samples,
                   std::span<const SessionEvent> events);
  void endSession(std::int64_t session, const std::string& status);
  // Replaces the session's metrics and score (0..100) with its breakdown (JSON text).
  void writeScore(std::int64_t session, std::span<const Metric> metrics, double score,
                  const std::string& breakdownJson) override;

  std::vector<TraineeInfo> trainees() const override;
  std::vector<SessionInfo> sessions(const std::string& trainee = {}) const override;
  SessionInfo session(std::int64_t id) const override;
  std::int64_t findSession(const std::string& text) const override;
  std::vector<core::ServoSample> samples(std::int64_t session) const override;
  // The same samples, in the same order, given to `take` a piece at a time as they are read:
  // pieces of `pieceSize` (> 0), the last one shorter. Memory stays one piece, however long the
  // session. Returns how many samples it gave.
  std::uint64_t forEachSamplePiece(
      std::int64_t session, std::size_t pieceSize,
      const std::function<void(std::span<const core::ServoSample>)>& take) const;
  std::optional<std::uint64_t> lastTick(std::int64_t session) const;  // none without samples
  std::vector<SessionEvent> events(std::int64_t session) const override;
  std::vector<Metric> metrics(std::int64_t session) const override;
  std::string breakdown(std::int64_t session) const override;

  // Test hook for the failure paths, on this connection only: cap the file at `maxPages`
  // pages (PRAGMA max_page_count; 0 lifts the cap) as a full disk would, and refuse every
  // write (PRAGMA query_only) as a read-only file would.
  void restrictForTests(std::int64_t maxPages, bool queryOnly);

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace palpa::data
