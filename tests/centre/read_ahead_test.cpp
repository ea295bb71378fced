// readAhead: the pieces a reader gives reach the caller whole and in order while the reader
// runs ahead on its own thread, and a failure on either side ends both without a hang.
#include "palpa/centre/read_ahead.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

namespace palpa::centre {
namespace {

using Take = SampleTake;

// A feed of pieces of the given sizes, the samples' ticks 0, 1, 2, ... across them; counts
// the pieces it has given in `given`.
SampleFeed countingFeed(std::vector<std::size_t> sizes, std::atomic<int>& given) {
  return [sizes, &given](const Take& take) {
    std::uint64_t tick = 0;
    for (const std::size_t n : sizes) {
      std::vector<core::ServoSample> piece(n);
      for (core::ServoSample& s : piece) s.tick = tick++;
      take(piece);
      ++given;
    }
  };
}

TEST(ReadAhead, EveryPieceArrivesWholeAndInOrder) {
  const std::vector<std::size_t> sizes = {1, 1000, 7, 0, 1000, 999, 3, 1000};
  for (const std::size_t depth : {1, 2, 4}) {
    std::atomic<int> given{0};
    std::vector<std::size_t> seenSizes;
    std::vector<std::uint64_t> ticks;
    readAhead(countingFeed(sizes, given), depth, [&](std::span<const core::ServoSample> piece) {
      seenSizes.push_back(piece.size());
      for (const core::ServoSample& s : piece) ticks.push_back(s.tick);
    });
    EXPECT_EQ(seenSizes, sizes) << "depth " << depth;
    ASSERT_EQ(ticks.size(), 4010u);
    for (std::size_t k = 0; k < ticks.size(); ++k) ASSERT_EQ(ticks[k], k) << "depth " << depth;
  }
}

TEST(ReadAhead, AnEmptyFeedTakesNothing) {
  int taken = 0;
  readAhead([](const Take&) {}, 4, [&](std::span<const core::ServoSample>) { ++taken; });
  EXPECT_EQ(taken, 0);
}

TEST(ReadAhead, TheReaderRunsAheadWhileTheCallerHoldsAPiece) {
  std::atomic<int> given{0};
  int reachedAhead = -1;
  readAhead(countingFeed(std::vector<std::size_t>(10, 100), given), 4,
            [&](std::span<const core::ServoSample> piece) {
              if (piece.front().tick != 0) return;
              // Holding the first piece: the reader fills the other 3 slots meanwhile (it
              // counts a piece given once the ring has taken it, so 4 in all).
              const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
              while (given.load() < 4 && std::chrono::steady_clock::now() < until) {
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
              }
              std::this_thread::sleep_for(std::chrono::milliseconds(20));
              reachedAhead = given.load();
            });
  EXPECT_EQ(reachedAhead, 4) << "the reader fills the ring, and no further";
  EXPECT_EQ(given.load(), 10);
}

TEST(ReadAhead, AReadersFailureReachesTheCallerAfterThePiecesBeforeIt) {
  int taken = 0;
  const SampleFeed failing = [](const Take& take) {
    std::vector<core::ServoSample> piece(5);
    for (int k = 0; k < 3; ++k) take(piece);
    throw std::runtime_error("station.db: database disk image is malformed");
  };
  try {
    readAhead(failing, 2, [&](std::span<const core::ServoSample>) { ++taken; });
    FAIL() << "the reader's failure was lost";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "station.db: database disk image is malformed");
  }
  EXPECT_EQ(taken, 3);
}

TEST(ReadAhead, ACallersFailureStopsTheReader) {
  std::atomic<int> given{0};
  // A reader that would never end on its own.
  const SampleFeed endless = [&](const Take& take) {
    std::vector<core::ServoSample> piece(10);
    for (;;) {
      take(piece);
      ++given;
    }
  };
  int taken = 0;
  EXPECT_THROW(readAhead(endless, 3,
                         [&](std::span<const core::ServoSample>) {
                           if (++taken == 5) throw std::runtime_error("server went away");
                         }),
               std::runtime_error);
  EXPECT_EQ(taken, 5);
  // Stopped at its next piece: at most the ring's worth past the failing one.
  EXPECT_LE(given.load(), 5 + 3);
}

}  // namespace
}  // namespace palpa::centre
