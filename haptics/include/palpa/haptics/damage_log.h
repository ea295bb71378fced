#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "palpa/haptics/servo_sample.h"

namespace palpa::haptics {

// One crush or tear the tools did.
struct DamageRecord {
  std::uint64_t tick = 0;
  double time_s = 0.0;
  double contact_mm[3] = {};  // where the jaws held (ServoSample::contact_mm), deformed
  double severity = 0.0;      // ServoSample::damage: over its threshold, >= 1
  bool tear = false;          // kTorn, else kCrushed
};

// The session's crushes and tears, for the render side (the bruises): the newest sample's
// triple buffer shows a frame one tick in ~16, so a damage on a tick in between would be missed.
// The servo thread appends (no allocation, no lock: a copy into the next slot, then a release
// store of the count); any thread reads the first count() records, which never change once
// counted. Beyond kCapacity the records are counted as lost, not kept.
class DamageLog {
 public:
  static constexpr std::size_t kCapacity = 256;

  // Servo thread: appends the sample's damage if it carries kCrushed or kTorn.
  void record(const ServoSample& s) noexcept {
    if ((s.toolEvents & (kCrushed | kTorn)) == 0) return;
    const std::size_t n = m_count.load(std::memory_order_relaxed);
    if (n == kCapacity) {
      m_lost.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    DamageRecord& r = m_records[n];
    r.tick = s.tick;
    r.time_s = s.time_s;
    for (int i = 0; i < 3; ++i) r.contact_mm[i] = s.contact_mm[i];
    r.severity = s.damage;
    r.tear = (s.toolEvents & kTorn) != 0;
    m_count.store(n + 1, std::memory_order_release);
  }

  // Any thread: the records [0, count()) are complete.
  std::size_t count() const noexcept { return m_count.load(std::memory_order_acquire); }
  const DamageRecord& operator[](std::size_t k) const noexcept { return m_records[k]; }
  std::uint64_t lost() const noexcept { return m_lost.load(std::memory_order_relaxed); }

 private:
  std::array<DamageRecord, kCapacity> m_records{};
  std::atomic<std::size_t> m_count{0};
  std::atomic<std::uint64_t> m_lost{0};
};

}  // namespace palpa::haptics
