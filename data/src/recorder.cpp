#include "palpa/data/recorder.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <utility>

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
      m_batch(settings.batch > 0 ? settings.batch : 1) {
  // A missing session fails here, not at every flush.
  m_store.session(session);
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
  drainAndWrite();  // what the servo pushed before stop(), and a last try for what is pending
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
    }
    m_pendingEvents.push_back({t_us, kind, std::move(detail)});
  }
  // Safety bits hold while the condition lasts: an event where one begins.
  const std::uint32_t before = m_haveLast ? m_last.safetyEvents : 0u;
  const std::uint32_t rising = s.safetyEvents & ~before;
  if ((rising & core::kClamped) != 0) {
    // What the simulation asked for, beyond the clamp [N].
    m_pendingEvents.push_back({t_us, "force_limit",
                               "simulated " + fixed(1e-3 * norm3(s.simForce_mN), 3) +
                                   " N clamped to " + fixed(1e-3 * norm3(s.force_mN), 3) + " N"});
  }
  std::string names;
  for (const auto& [bit, name] : core::kSafetyEventNames) {
    if (bit == core::kClamped) continue;  // its own event, force_limit
    if ((rising & bit) == 0) continue;
    if (!names.empty()) names += ",";
    names += name;
  }
  if (!names.empty()) m_pendingEvents.push_back({t_us, "safety", std::move(names)});
  m_pending.push_back(s);
  m_last = s;
  m_haveLast = true;
}

void Recorder::drainAndWrite() noexcept {
  std::lock_guard<std::mutex> lock(m_writeMutex);
  std::string error;
  std::uint64_t written = 0;
  try {
    // At most one ring's worth per flush, so a producer faster than the drain cannot hold the
    // recorder here; after the servo has stopped that is everything it pushed.
    std::size_t drained = 0;
    while (drained < m_ring.capacity()) {
      const std::size_t n = m_ring.pop(m_batch.data(), m_batch.size());
      if (n == 0) break;
      for (std::size_t k = 0; k < n; ++k) take(m_batch[k]);
      drained += n;
    }
    if (!m_pending.empty() || !m_pendingEvents.empty()) {
      // One transaction; on failure it is rolled back and everything stays pending.
      m_store.appendBatch(m_session, m_pending, m_pendingEvents);
      written = m_pending.size();
      m_pending.clear();
      m_pendingEvents.clear();
    } else {
      return;
    }
  } catch (const std::exception& e) {
    error = e.what();
    if (error.empty()) error = "unknown error";
  } catch (...) {
    error = "unknown error";
  }
  std::lock_guard<std::mutex> statsLock(m_statsMutex);
  if (error.empty()) {
    m_stats.samplesWritten += written;
    ++m_stats.transactions;
  } else {
    ++m_stats.errors;
    m_stats.lastError = std::move(error);
  }
  m_stats.samplesPending = m_pending.size();
}

}  // namespace palpa::data
