#include "palpa/core/triple_buffer.h"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <thread>

namespace palpa::core {
namespace {

TEST(TripleBuffer, ReaderSeesOnlyPublishedValuesAndTheNewest) {
  TripleBuffer<int> buffer;
  EXPECT_FALSE(buffer.take());
  buffer.back() = 1;
  buffer.publish();
  buffer.back() = 2;
  buffer.publish();
  ASSERT_TRUE(buffer.take());
  EXPECT_EQ(buffer.front(), 2);
  EXPECT_FALSE(buffer.take());  // nothing new since
  EXPECT_EQ(buffer.front(), 2);
  buffer.back() = 3;
  buffer.publish();
  ASSERT_TRUE(buffer.take());
  EXPECT_EQ(buffer.front(), 3);
}

TEST(TripleBuffer, ConcurrentReaderNeverSeesATornOrOlderValue) {
  // Each value is 64 copies of one counter: a torn read would mix two counters.
  using Block = std::array<long, 64>;
  TripleBuffer<Block> buffer;
  constexpr long kWrites = 200000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (long i = 1; i <= kWrites; ++i) {
      buffer.back().fill(i);
      buffer.publish();
    }
    done = true;
  });
  long last = 0;
  long reads = 0;
  bool consistent = true;
  for (;;) {
    const bool finished = done.load();
    if (!buffer.take()) {
      if (finished) break;
      continue;
    }
    const Block& b = buffer.front();
    for (const long v : b) consistent = consistent && v == b[0];
    consistent = consistent && b[0] > last;
    last = b[0];
    ++reads;
  }
  producer.join();
  EXPECT_TRUE(consistent);
  EXPECT_GT(reads, 0);
  EXPECT_EQ(buffer.front()[0], kWrites);
}

}  // namespace
}  // namespace palpa::core
