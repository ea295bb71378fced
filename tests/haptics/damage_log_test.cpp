// The damage log: the servo thread appends every crush and tear without allocating, a reader
// on another thread sees each record complete and once, and a full log counts what it loses.
#include "palpa/haptics/damage_log.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "alloc_counter.h"

namespace palpa::haptics {
namespace {

ServoSample damaged(std::uint64_t tick, std::uint32_t events, double severity) {
  ServoSample s;
  s.tick = tick;
  s.time_s = 1e-3 * static_cast<double>(tick);
  s.toolEvents = events;
  s.contact_mm[0] = static_cast<double>(tick);
  s.contact_mm[1] = -2.0 * static_cast<double>(tick);
  s.contact_mm[2] = 45.0;
  s.damage = severity;
  return s;
}

TEST(DamageLog, KeepsEveryCrushAndTearAndNothingElseWithoutAllocating) {
  DamageLog log;
  const std::size_t before = palpa::test::allocationCount();
  log.record(damaged(1, kGraspStarted, 0.0));
  log.record(damaged(2, kCrushed, 1.5));
  log.record(damaged(3, kSlipped, 0.0));
  log.record(damaged(4, kTorn | kGraspEnded, 1.25));
  EXPECT_EQ(palpa::test::allocationCount() - before, 0u);
  ASSERT_EQ(log.count(), 2u);
  EXPECT_EQ(log[0].tick, 2u);
  EXPECT_FALSE(log[0].tear);
  EXPECT_EQ(log[0].severity, 1.5);
  EXPECT_EQ(log[0].contact_mm[1], -4.0);
  EXPECT_EQ(log[1].tick, 4u);
  EXPECT_TRUE(log[1].tear);
  EXPECT_EQ(log[1].time_s, 4e-3);
  EXPECT_EQ(log.lost(), 0u);
}

TEST(DamageLog, AReaderOnAnotherThreadSeesEachRecordCompleteAndAFullLogCountsTheRest) {
  DamageLog log;
  const std::size_t total = DamageLog::kCapacity + 10;
  std::atomic<bool> done{false};
  std::atomic<int> torn{0};
  std::thread reader([&] {
    std::size_t seen = 0;
    while (!done.load() || seen < log.count()) {
      for (const std::size_t n = log.count(); seen < n; ++seen) {
        const DamageRecord& r = log[seen];
        // Written before the count that published it: every field of tick `seen + 1`.
        if (r.tick != seen + 1 || r.contact_mm[0] != static_cast<double>(r.tick) ||
            r.severity != 1.0 + static_cast<double>(r.tick)) {
          torn.fetch_add(1);
        }
      }
    }
  });
  for (std::uint64_t k = 1; k <= total; ++k) log.record(damaged(k, kCrushed, 1.0 + k));
  done.store(true);
  reader.join();
  EXPECT_EQ(torn.load(), 0);
  EXPECT_EQ(log.count(), DamageLog::kCapacity);
  EXPECT_EQ(log.lost(), 10u);
}

}  // namespace
}  // namespace palpa::haptics
