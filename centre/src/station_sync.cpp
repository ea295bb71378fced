#include "palpa/centre/station_sync.h"

#include <chrono>

#include "palpa/centre/session_upload.h"

namespace palpa::centre {

SyncReport syncStation(const data::SessionStore& store, SessionUploader& server,
                       const std::function<void(const data::SessionInfo&, bool sent)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  SyncReport report;
  for (const data::SessionInfo& info : store.sessions()) {
    if (info.status != "completed" && info.status != "interrupted") {
      ++report.stillRunning;
      continue;
    }
    // Asking first spares reading a session's samples the server already has.
    bool sent = false;
    if (!server.has(info.uuid)) {
      SessionUpload upload;
      upload.info = info;
      upload.samples = store.samples(info.id);
      upload.events = store.events(info.id);
      upload.metrics = store.metrics(info.id);
      upload.breakdownJson = store.breakdown(info.id);
      sent = server.upload(upload) == UploadStatus::Sent;
      if (sent) report.samples += upload.samples.size();
    }
    ++(sent ? report.sent : report.alreadyThere);
    if (progress) progress(info, sent);
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace palpa::centre
