#pragma once

// Where a command reads recorded sessions from: the centre server (--server URL, or
// PALPA_SERVER when neither --db nor --server is given) or a station's database (--db FILE,
// else the user's).
#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "palpa/data/session_source.h"

namespace palpa::app {

struct SourceOptions {
  std::string db;
  std::string server;
};

// Adds --db and --server (each excludes the other) to `command`.
void addSourceOptions(CLI::App* command, SourceOptions& options);
// The server to read from, if any: --server, else PALPA_SERVER unless --db was given.
std::string serverOf(const SourceOptions& options);
std::unique_ptr<data::SessionSource> openSource(const SourceOptions& options);

}  // namespace palpa::app
