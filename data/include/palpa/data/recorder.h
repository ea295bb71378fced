#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "palpa/core/servo_sample.h"
#include "palpa/core/spsc_ring.h"
#include "palpa/data/session_store.h"

namespace palpa::data {

class SampleSpill;  // data/src/sample_spill.h

struct RecorderSettings {
  double flushEvery_s = 0.1;  // a kill -9 loses at most this much (and the batch in flight)
  std::size_t batch = 4096;   // samples taken from the ring at a time, and per spill chunk
  // The most samples held in memory while the database refuses writes: 8192 samples of 224
  // bytes, 1.8 MB, 8.2 s at 1 kHz. Beyond it they go to the spill file.
  std::size_t pendingCap = 8192;
};

struct RecorderStats {
  std::uint64_t samplesWritten = 0;
  std::uint64_t samplesPending = 0;  // taken from the ring, not yet in the database: in memory
                                     // or in the spill file
  std::uint64_t samplesSpilled = 0;  // of those, in the spill file
  std::uint64_t samplesDropped = 0;  // lost: neither the database nor the spill took them
  std::uint64_t pendingPeak = 0;     // the most samples in memory at once (<= pendingCap)
  std::uint64_t transactions = 0;    // committed
  std::uint64_t errors = 0;          // failed transactions
  std::string lastError;   // the latest failure, kept after a later success; empty if none
  std::string spillError;  // the latest failure to write the spill file; empty if none
};

// The recorder thread: drains the servo loop's sample ring into the store in batched
// transactions, and derives the session's events from the samples' event bits (grasp and
// contact start and end, force clamp and other safety events, as they begin). It owns its
// own connection to the database. When a write fails (disk full, read-only database) the
// session goes on: the samples are kept in memory and retried at the next flush, the error
// is counted and reported, and what was already written stays. Memory holds at most
// `pendingCap` samples; beyond that they and their events go to a spill file beside the
// database (SampleSpill), which is merged in tick order, before anything newer, once the
// database takes writes again, and then deleted. If the spill cannot be written either, the
// oldest samples in memory are dropped, counted and told in an "error" event, so that the
// most recent stay. stop() drains the ring and makes a last attempt; what the database still
// refuses then is spilled, and the next open of the database merges it (also after a crash).
class Recorder {
 public:
  Recorder(const std::string& dbPath, std::int64_t session, core::SpscRing<core::ServoSample>& ring,
           const RecorderSettings& settings = {});
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  void start();
  void stop();
  // Drains and writes once on the calling thread (for runs without a recorder thread).
  void flush();
  RecorderStats stats() const;

  // Test hook: SessionStore::restrictForTests on the recorder's own connection.
  void restrictForTests(std::int64_t maxPages, bool queryOnly);

 private:
  void run();
  // One flush: the spill, then everything in the ring through m_pending (at most pendingCap
  // at a time) into the database, or the spill while it refuses. `last`: spill what stays in
  // memory. Never throws.
  void drainAndWrite(bool last = false) noexcept;
  void take(const core::ServoSample& sample);  // queues the sample and the events it begins
  // Pending samples and events to the spill file; if it refuses and `makeRoom`, drops the
  // oldest quarter of the cap instead. Returns the spill's error, empty on success.
  std::string offload(bool makeRoom);

  SessionStore m_store;
  std::int64_t m_session;
  core::SpscRing<core::ServoSample>& m_ring;
  RecorderSettings m_settings;
  std::vector<core::ServoSample> m_batch;    // one pop's worth, and one spill chunk's to merge
  std::vector<core::ServoSample> m_pending;  // reserved at pendingCap, never beyond
  std::unique_ptr<SampleSpill> m_spill;
  std::vector<SessionEvent> m_pendingEvents;
  std::uint64_t m_dropped = 0;
  std::uint64_t m_peak = 0;
  core::ServoSample m_last;  // the previous sample, for the lost-ticks check
  std::uint32_t m_lastSafety[core::kMaxHands] = {};  // each hand's previous safety bits
  bool m_haveLast = false;
  std::mutex m_writeMutex;          // one drain at a time: the ring has a single consumer
  mutable std::mutex m_statsMutex;  // recorder thread vs stats() readers, never the servo
  RecorderStats m_stats;
  std::atomic<bool> m_running{false};
  std::mutex m_wakeMutex;  // with m_wake: stop() cuts the wait between flushes short
  std::condition_variable m_wake;
  std::thread m_thread;
};

}  // namespace palpa::data
