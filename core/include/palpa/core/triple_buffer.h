#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace palpa::core {

// Lock-free single-producer single-consumer triple buffer: the producer (the 1 kHz loop)
// always has a slot to write and never waits; the consumer (the renderer) always reads the
// newest complete value. Slots are preallocated by the caller through slot(); publishing and
// taking only exchange an index. State: bits 0-1 the middle slot, bit 2 set when it is new.
template <class T>
class TripleBuffer {
 public:
  // Set-up only, before the two threads start: every slot, to size them.
  T& slot(int i) { return m_slots[i]; }

  // Producer: the slot to fill, then publish() to hand it over.
  T& back() noexcept { return m_slots[m_back]; }
  void publish() noexcept {
    const std::uint8_t old =
        m_state.exchange(static_cast<std::uint8_t>(m_back | kFresh), std::memory_order_acq_rel);
    m_back = old & kIndex;
  }

  // Consumer: takes the newest published value if there is one; returns whether it did.
  bool take() noexcept {
    if ((m_state.load(std::memory_order_acquire) & kFresh) == 0) return false;
    const std::uint8_t old =
        m_state.exchange(static_cast<std::uint8_t>(m_front), std::memory_order_acq_rel);
    m_front = old & kIndex;
    return true;
  }
  const T& front() const noexcept { return m_slots[m_front]; }

 private:
  static constexpr std::uint8_t kIndex = 3;
  static constexpr std::uint8_t kFresh = 4;
  std::array<T, 3> m_slots{};
  std::uint8_t m_back = 0;               // producer's
  std::uint8_t m_front = 1;              // consumer's
  std::atomic<std::uint8_t> m_state{2};  // the middle slot, not fresh
};

}  // namespace palpa::core
