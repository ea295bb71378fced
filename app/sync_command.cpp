// palpa sync: the station's finished sessions sent to the centre server.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "commands.h"
#include "palpa/centre/centre_schema.h"
#include "palpa/centre/session_upload.h"
#include "palpa/centre/station_sync.h"
#include "palpa/core/load_error.h"
#include "palpa/data/session_store.h"

namespace palpa::app {
namespace {

struct SyncOptions {
  std::string server;
  std::string db;
  int retries = 0;
  int jobs = 2;
  bool quiet = false;
};

centre::SyncReport syncOnce(const SyncOptions& o, const std::string& db) {
  {
    // A server that has never seen a palpa station gets the schema first (as its owner).
    centre::CentreDb centre(o.server);
    if (centre.schemaVersion() < centre::kCentreSchemaVersion) centre.migrate();
  }
  return centre::syncStation(db, o.server, o.jobs, [&](const data::SessionInfo& s, bool sent) {
    if (sent && !o.quiet) {
      std::printf("sent session %lld (%s) of %s: %lld samples\n", static_cast<long long>(s.id),
                  s.uuid.c_str(), s.trainee.c_str(), static_cast<long long>(s.samples));
      std::fflush(stdout);
    }
  });
}

int runSync(const SyncOptions& o) {
  if (o.server.empty()) {
    throw std::invalid_argument("sync: no server: give --server URL or set PALPA_SERVER");
  }
  const std::string db = o.db.empty() ? data::SessionStore::defaultPath() : o.db;
  // Backoff 1, 2, 4, ... s, at most 60 s between attempts: a sync is idempotent, so a retry
  // after any failure sends only what the server still lacks.
  double wait_s = 1.0;
  for (int attempt = 0;; ++attempt) {
    try {
      const centre::SyncReport r = syncOnce(o, db);
      std::printf(
          "sync: %d sent (%llu samples in %.1f s), %d already on the server, %d not "
          "finished\n",
          r.sent, static_cast<unsigned long long>(r.samples), r.seconds, r.alreadyThere,
          r.stillRunning);
      return 0;
    } catch (const LoadError& e) {
      if (attempt >= o.retries) throw;
      std::fprintf(stderr, "palpa sync: %s; retrying in %.0f s (%d of %d)\n", e.what(), wait_s,
                   attempt + 1, o.retries);
      std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
      wait_s = std::min(2.0 * wait_s, 60.0);
    }
  }
}

}  // namespace

Action addSyncCommand(CLI::App& app) {
  auto options = std::make_shared<SyncOptions>();
  CLI::App* sync = app.add_subcommand(
      "sync", "Send this station's finished sessions to the centre server (PostgreSQL)");
  sync->add_option("--server", options->server,
                   "the centre server's libpq URL, e.g. postgresql://centre/palpa?user=station1 "
                   "(the password from ~/.pgpass, PGPASSFILE or PGPASSWORD)")
      ->envname("PALPA_SERVER");
  sync->add_option("--db", options->db, "the station's session database (default: the user's)");
  sync->add_option("--retry", options->retries,
                   "if the server cannot be reached or fails, try again this many times, waiting "
                   "1, 2, 4, ... s (at most 60 s) between")
      ->check(CLI::NonNegativeNumber);
  sync->add_option("--jobs", options->jobs, "sessions sent side by side, each on its connection")
      ->check(CLI::Range(1, 16));
  sync->add_flag("--quiet", options->quiet, "print only the summary");
  return [options] { return runSync(*options); };
}

}  // namespace palpa::app
