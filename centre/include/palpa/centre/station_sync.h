#pragma once

// `palpa sync`: a station's finished sessions sent to the centre server.
#include <cstdint>
#include <functional>
#include <string>

#include "palpa/data/session_store.h"

namespace palpa::centre {

class SessionUploader;

struct SyncReport {
  int sent = 0;               // sessions this run stored on the server
  int alreadyThere = 0;       // sessions the server had
  int stillRunning = 0;       // being recorded (or failed): not sent
  std::uint64_t samples = 0;  // the sent sessions' samples
  double seconds = 0.0;       // wall time of the whole run
};

// Sends every completed or interrupted session of `store` that the server lacks, each in one
// transaction, in start order; `progress` (if set) hears of each after it is decided. Running
// it again sends nothing; a run cut off mid-session leaves nothing of that session on the
// server, and the next run sends it whole. Throws LoadError naming the server, or the
// database, on the first failure; the sessions sent before it stay sent.
SyncReport syncStation(
    const data::SessionStore& store, SessionUploader& server,
    const std::function<void(const data::SessionInfo&, bool sent)>& progress = {});
// The same over `connections` connections at once (each session still one transaction on one
// of them), each thread with its own connection to the database at `dbPath`: the server
// takes a connection's COPY on one core, so several take it on several. `progress` is called
// from those threads, one at a time. On the first failure the others finish the session they
// are sending, and it is thrown.
SyncReport syncStation(
    const std::string& dbPath, const std::string& url, int connections,
    const std::function<void(const data::SessionInfo&, bool sent)>& progress = {});

}  // namespace palpa::centre
