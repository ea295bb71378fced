#include "source_options.h"

#include <cstdlib>

#include "palpa/centre/centre_source.h"
#include "palpa/data/session_store.h"

namespace palpa::app {

void addSourceOptions(CLI::App* command, SourceOptions& options) {
  CLI::Option* db = command->add_option("--db", options.db, "the station's session database");
  command
      ->add_option("--server", options.server,
                   "the centre server's libpq URL instead (default: $PALPA_SERVER; the "
                   "password from ~/.pgpass, PGPASSFILE or PGPASSWORD)")
      ->excludes(db);
}

std::string serverOf(const SourceOptions& options) {
  if (!options.server.empty() || !options.db.empty()) return options.server;
  const char* env = std::getenv("PALPA_SERVER");
  return env != nullptr ? env : "";
}

std::unique_ptr<data::SessionSource> openSource(const SourceOptions& options) {
  const std::string server = serverOf(options);
  if (!server.empty()) return std::make_unique<centre::CentreSource>(server);
  return std::make_unique<data::SessionStore>(options.db.empty() ? data::SessionStore::defaultPath()
                                                                 : options.db);
}

}  // namespace palpa::app
