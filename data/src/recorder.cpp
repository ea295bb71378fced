#include "palpa/data/recorder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <utility>

#include "sample_spill.h"

namespace palpa::data {
namespace {

std::int64_t microseconds(double time_s) {
  return std::isfinite(time_s) ? std::llround(time_s * 1e6) : 0;
}

double norm3(const double v[3]) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

std::string fixed(double value, int decimals) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

}  // namespace

Recorder::Recorder(const std::string& dbPath, std::int64_t session,
                   core::SpscRing<core::ServoSample>& ring, const RecorderSettings& settings)
    : m_store(dbPath),
      m_session(session),
      m_ring(ring),
      m_settings(settings),
      m_batch(settings.batch > 0 ? settings.batch : 1),
      m_spill(std::make_unique<SampleSpill>(dbPath, session)) {
  // A missing session fails here, not at every flush.
  m_store.session(session);
  m_settings.pendingCap = std::max<std::size_t>(m_settings.pendingCap, 1);
  m_pending.reserve(m_settings.pendingCap);  // all the memory pending samples will take
}

Recorder::~Recorder() {
  try {
    stop();
  } catch (...) {
    // stop() reports through stats(); a destructor must not throw.
  }
}

void Recorder::start() {
  if (m_thread.joinable()) return;
  m_running.store(true, std::memory_order_release);
  m_thread = std::thread(&Recorder::run, this);
}

void Recorder::stop() {
  {
    // Under the wake mutex, so the thread cannot miss the change between its check and wait.
    std::lock_guard<std::mutex> lock(m_wakeMutex);
    m_running.store(false, std::memory_order_release);
  }
  m_wake.notify_all();
  if (m_thread.joinable()) m_thread.join();
  drainAndWrite(true);  // what the servo pushed before stop(), and a last try for what is pending
}

void Recorder::flush() {
  drainAndWrite();
}

RecorderStats Recorder::stats() const {
  std::lock_guard<std::mutex> lock(m_statsMutex);
  return m_stats;
}

void Recorder::restrictForTests(std::int64_t maxPages, bool queryOnly) {
  std::lock_guard<std::mutex> lock(m_writeMutex);
  m_store.restrictForTests(maxPages, queryOnly);
}

void Recorder::run() {
  const std::chrono::duration<double> period(m_settings.flushEvery_s);
  while (m_running.load(std::memory_order_acquire)) {
    {
      std::unique_lock<std::mutex> lock(m_wakeMutex);
      m_wake.wait_for(lock, period, [this] { return !m_running.load(std::memory_order_acquire); });
    }
    if (!m_running.load(std::memory_order_acquire)) break;  // stop() makes the last flush
    drainAndWrite();
  }
}

namespace {

// An event's detail, with the hand named for the right hand's (a one-handed session's details
// are as they were).
std::string handed(const core::ServoSample& s, std::string detail) {
  if (s.hand == 0) return detail;
  return detail.empty() ? "right hand" : "right hand: " + detail;
}

}  // namespace

void Recorder::take(const core::ServoSample& s) {
  const std::int64_t t_us = microseconds(s.time_s);
  // Ticks count every servo period, so a jump means the ring was full and dropped samples.
  if (m_haveLast && s.tick > m_last.tick + 1) {
    m_pendingEvents.push_back({t_us, "error",
                               std::to_string(s.tick - m_last.tick - 1) +
                                   " samples lost before tick " + std::to_string(s.tick) +
                                   " (the recorder's ring was full)"});
  }
  // Tool events are one-tick bits: each set bit is one occurrence.
  for (const auto& [bit, kind] : core::kToolEventNames) {
    if ((s.toolEvents & core::kRecordedToolEvents & bit) == 0) continue;
    std::string detail;
    if (bit == core::kGraspStarted || bit == core::kGraspEnded) {
      detail = "grasp " + std::to_string(s.graspId);
    } else if (bit == core::kSlipped || bit == core::kCrushed || bit == core::kTorn) {
      // Where the jaws held: "grasp 4 at (x, y, z) mm", and for damage its severity (the
      // pressure or strain over its threshold): "... severity 1.50".
      detail = "grasp " + std::to_string(s.graspId) + " at (" + fixed(s.contact_mm[0], 2) + ", " +
               fixed(s.contact_mm[1], 2) + ", " + fixed(s.contact_mm[2], 2) + ") mm";
      if (bit != core::kSlipped) detail += " severity " + fixed(s.damage, 3);
    }
    m_pendingEvents.push_back({t_us, kind, handed(s, std::move(detail))});
  }
  // Safety bits hold while the condition lasts: an event where one begins, in each hand's own
  // samples.
  const int hand = std::min<int>(s.hand, core::kMaxHands - 1);
  const std::uint32_t before = m_lastSafety[hand];
  m_lastSafety[hand] = s.safetyEvents;
  const std::uint32_t rising = s.safetyEvents & ~before;
  if ((rising & core::kClamped) != 0) {
    // What the simulation asked for, beyond the clamp [N].
    m_pendingEvents.push_back(
        {t_us, "force_limit",
         handed(s, "simulated " + fixed(1e-3 * norm3(s.simForce_mN), 3) + " N clamped to " +
                       fixed(1e-3 * norm3(s.force_mN), 3) + " N")});
  }
  std::string names;
  for (const auto& [bit, name] : core::kSafetyEventNames) {
    if (bit == core::kClamped) continue;  // its own event, force_limit
    if ((rising & bit) == 0) continue;
    if (!names.empty()) names += ",";
    names += name;
  }
  if (!names.empty()) m_pendingEvents.push_back({t_us, "safety", handed(s, std::move(names))});
  m_pending.push_back(s);
  m_peak = std::max<std::uint64_t>(m_peak, m_pending.size());
  m_last = s;
  m_haveLast = true;
}

std::string Recorder::offload(bool makeRoom) {
  std::string error;
  try {
    m_spill->append(m_pending, m_pendingEvents, m_batch.size());
    m_pending.clear();
    m_pendingEvents.clear();
    return error;
  } catch (const std::exception& e) {
    error = e.what();
  } catch (...) {
    error = "unknown error";
  }
  if (error.empty()) error = "unknown error";
  if (makeRoom && !m_pending.empty()) {
    // A quarter of the cap at a time (2 s at 1 kHz by default): room for the next flushes,
    // and the most recent samples kept.
    const std::size_t n = std::max<std::size_t>(m_settings.pendingCap / 4, 1);
    const std::size_t dropped = std::min(n, m_pending.size());
    const core::ServoSample& first = m_pending.front();
    const core::ServoSample& lastDropped = m_pending[dropped - 1];
    m_pendingEvents.push_back({microseconds(first.time_s), "error",
                               std::to_string(dropped) + " samples dropped, ticks " +
                                   std::to_string(first.tick) + " to " +
                                   std::to_string(lastDropped.tick) +
                                   " (neither the database nor the spill file took them)"});
    m_pending.erase(m_pending.begin(), m_pending.begin() + static_cast<std::ptrdiff_t>(dropped));
    m_dropped += dropped;
  }
  return error;
}

void Recorder::drainAndWrite(bool last) noexcept {
  std::lock_guard<std::mutex> lock(m_writeMutex);
  std::string error;       // the database's refusal, if any: no other write is tried after it
  std::string spillError;  // the spill file's
  std::uint64_t written = 0;
  std::uint64_t committed = 0;
  bool tried = false;
  const auto attempt = [&](auto&& write) {
    tried = true;
    try {
      write();
      ++committed;
      return;
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
    }
    if (error.empty()) error = "unknown error";
  };
  try {
    // The spill holds older samples than memory, so it goes first and memory waits for it:
    // the database never holds a tick past a spilled one, which the merge's skip relies on.
    if (!m_spill->empty()) attempt([&] { m_spill->mergeInto(m_store, m_batch, written); });
    // At most one ring's worth per flush, so a producer faster than the drain cannot hold the
    // recorder here; after the servo has stopped that is everything it pushed. Memory takes
    // at most pendingCap at a time: at the cap it is written, or spilled while the database
    // refuses.
    const std::size_t cap = m_settings.pendingCap;
    std::size_t drained = 0;
    for (;;) {
      std::size_t n = 0;
      if (drained < m_ring.capacity() && m_pending.size() < cap) {
        n = m_ring.pop(m_batch.data(), std::min(m_batch.size(), cap - m_pending.size()));
        for (std::size_t k = 0; k < n; ++k) take(m_batch[k]);
        drained += n;
      }
      const bool full = m_pending.size() >= cap;
      if (n > 0 && !full) continue;
      if (error.empty() && (!m_pending.empty() || !m_pendingEvents.empty())) {
        // One transaction; on failure it is rolled back and everything stays pending.
        attempt([&] {
          m_store.appendBatch(m_session, m_pending, m_pendingEvents);
          written += m_pending.size();
          m_pending.clear();
          m_pendingEvents.clear();
        });
      }
      if (!error.empty() && (full || last)) {
        std::string refused = offload(full);
        if (!refused.empty()) spillError = std::move(refused);
      }
      if (!full) break;
    }
  } catch (const std::exception& e) {
    tried = true;
    error = e.what();
  } catch (...) {
    tried = true;
    error = "unknown error";
  }
  if (!tried) return;
  std::lock_guard<std::mutex> statsLock(m_statsMutex);
  m_stats.samplesWritten += written;
  m_stats.transactions += committed;
  if (!error.empty()) {
    ++m_stats.errors;
    m_stats.lastError = std::move(error);
  }
  if (!spillError.empty()) m_stats.spillError = std::move(spillError);
  m_stats.samplesSpilled = m_spill->samples();
  m_stats.samplesPending = m_pending.size() + m_spill->samples();
  m_stats.samplesDropped = m_dropped;
  m_stats.pendingPeak = m_peak;
}

}  // namespace palpa::data
