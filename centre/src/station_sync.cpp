#include "palpa/centre/station_sync.h"

#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "palpa/centre/centre_schema.h"
#include "palpa/centre/read_ahead.h"
#include "palpa/centre/session_upload.h"

namespace palpa::centre {
namespace {

// Blocks read ahead of the one being sent: a few, so that neither side waits on the other's
// unevenness (about 300 KB each).
constexpr std::size_t kReadAheadBlocks = 4;

bool finished(const data::SessionInfo& info) {
  return info.status == "completed" || info.status == "interrupted";
}

// Sends `info` unless the server has it; true if this call stored it.
bool sendOne(const data::SessionStore& store, SessionUploader& server,
             const data::SessionInfo& info, std::uint64_t& samples) {
  // Asking first spares reading a session's samples the server already has.
  if (server.has(info.uuid)) return false;
  SessionUpload upload;
  upload.info = info;
  upload.sampleCount = static_cast<std::uint64_t>(info.samples);
  // Read from SQLite a block at a time while the server stores the blocks before.
  const SampleFeed read = [&](const SampleTake& take) {
    store.forEachSamplePiece(info.id, kSamplesPerBlock, take);
  };
  upload.samples = [&](const SampleTake& take) { readAhead(read, kReadAheadBlocks, take); };
  upload.events = store.events(info.id);
  upload.metrics = store.metrics(info.id);
  upload.breakdownJson = store.breakdown(info.id);
  if (server.upload(upload) != UploadStatus::Sent) return false;
  samples += upload.sampleCount;
  return true;
}

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

SyncReport syncStation(const data::SessionStore& store, SessionUploader& server,
                       const std::function<void(const data::SessionInfo&, bool sent)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  SyncReport report;
  server.checkStation(store.stationId());
  for (const data::SessionInfo& info : store.sessions()) {
    if (!finished(info)) {
      ++report.stillRunning;
      continue;
    }
    const bool sent = sendOne(store, server, info, report.samples);
    ++(sent ? report.sent : report.alreadyThere);
    if (progress) progress(info, sent);
  }
  report.seconds = since(t0);
  return report;
}

SyncReport syncStation(const std::string& dbPath, const std::string& url, int connections,
                       const std::function<void(const data::SessionInfo&, bool sent)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  SyncReport report;
  std::vector<data::SessionInfo> todo;
  {
    const data::SessionStore store(dbPath);
    SessionUploader(url).checkStation(store.stationId());
    for (const data::SessionInfo& info : store.sessions()) {
      if (finished(info)) {
        todo.push_back(info);
      } else {
        ++report.stillRunning;
      }
    }
  }
  std::atomic<std::size_t> next{0};
  std::mutex mutex;  // guards report, failure and progress
  std::exception_ptr failure;
  auto worker = [&] {
    try {
      // Each its own SQLite connection and server connection: a session still goes in one
      // transaction, the sessions side by side.
      const data::SessionStore store(dbPath);
      SessionUploader server(url);
      for (std::size_t k; (k = next.fetch_add(1)) < todo.size();) {
        std::uint64_t samples = 0;
        const bool sent = sendOne(store, server, todo[k], samples);
        const std::lock_guard<std::mutex> lock(mutex);
        ++(sent ? report.sent : report.alreadyThere);
        report.samples += samples;
        if (progress) progress(todo[k], sent);
      }
    } catch (...) {
      next.store(todo.size());  // the others stop after their session in flight
      const std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
    }
  };
  std::vector<std::thread> threads;
  for (int j = 1; j < connections; ++j) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  report.seconds = since(t0);
  return report;
}

}  // namespace palpa::centre
