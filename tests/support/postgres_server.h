#pragma once

// A real PostgreSQL server for a test: its own cluster in a fresh temporary folder, reached
// only through a Unix socket in that folder (no TCP), trust authentication, no fsync. The
// binaries are PostgreSQL's initdb and pg_ctl, found in PALPA_PG_BIN or the newest
// /usr/lib/postgresql/<version>/bin; without them the constructor throws, saying what to
// install. As root, the server's programs run as the `postgres` user, since initdb and the
// server refuse root.
#include <filesystem>
#include <string>
#include <vector>

namespace palpa::test {

class PostgresServer {
 public:
  // Initialises the cluster and starts the server; throws std::runtime_error with the
  // programs' output when either fails.
  PostgresServer();
  // Stops the server (immediately) and removes the folder.
  ~PostgresServer();
  PostgresServer(const PostgresServer&) = delete;
  PostgresServer& operator=(const PostgresServer&) = delete;

  // A libpq URL for `database` as `user` (the cluster's superuser by default), e.g.
  // postgresql:///postgres?host=/tmp/palpa-pg-XXXXXX&port=54329&user=postgres.
  std::string url(const std::string& database = "postgres",
                  const std::string& user = "postgres") const;

  // Stops the server (fast shutdown: connections are cut) and starts it again on the same
  // socket and data, for a fault test of a server gone mid-sync. Both wait until done.
  void stop();
  void start();
  bool running() const { return m_running; }

  const std::filesystem::path& folder() const { return m_folder; }

  // Waits (up to ~6 s, polling pg_stat_activity) until a query starting with `prefix` runs on
  // the server: to strike in the middle of a sync's COPY. False if none did.
  bool waitForActiveQuery(const std::string& prefix) const;

 private:
  // Runs a server program (as `postgres` when root) and throws with its output on failure.
  void run(const std::string& program, const std::vector<std::string>& arguments,
           const std::string& what) const;

  std::filesystem::path m_bin;
  std::filesystem::path m_folder;
  bool m_asPostgresUser = false;
  bool m_running = false;
};

}  // namespace palpa::test
