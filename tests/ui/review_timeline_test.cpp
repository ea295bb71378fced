#include "palpa/ui/review_timeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace palpa::ui {
namespace {

// 8 s of samples at 1 kHz: 0, 0.001, ..., 7.999 s (a typical session).
std::vector<double> kiloHertzTimes() {
  std::vector<double> times(8000);
  for (std::size_t i = 0; i < times.size(); ++i) times[i] = static_cast<double>(i) * 1e-3;
  return times;
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

TEST(ReviewTimeline, StartsPausedAtTheFirstSampleAtSpeedOne) {
  ReviewTimeline timeline(kiloHertzTimes());
  EXPECT_FALSE(timeline.playing());
  EXPECT_DOUBLE_EQ(timeline.time(), 0.0);
  EXPECT_EQ(timeline.index(), 0u);
  EXPECT_DOUBLE_EQ(timeline.speed(), 1.0);
  EXPECT_DOUBLE_EQ(timeline.start(), 0.0);
  EXPECT_DOUBLE_EQ(timeline.end(), 7.999);
  EXPECT_EQ(timeline.size(), 8000u);
  EXPECT_DOUBLE_EQ(timeline.fraction(), 0.0);
}

TEST(ReviewTimeline, SeeksToTheSampleAtOrBeforeTheTime) {
  const std::vector<double> times = kiloHertzTimes();
  ReviewTimeline timeline(times);
  timeline.seek(2.5004);
  EXPECT_DOUBLE_EQ(timeline.time(), 2.5004);
  EXPECT_EQ(timeline.index(), 2500u);
  timeline.seek(2.5009);
  EXPECT_EQ(timeline.index(), 2500u);
  // Exactly on a sample's time: that sample.
  for (std::size_t i : {0u, 1u, 999u, 2500u, 4321u, 7998u, 7999u}) {
    timeline.seek(times[i]);
    EXPECT_EQ(timeline.index(), i) << "at " << times[i] << " s";
  }
}

TEST(ReviewTimeline, SeekClampsToBothEndsAndIgnoresNaN) {
  ReviewTimeline timeline(kiloHertzTimes());
  timeline.seek(-3.0);
  EXPECT_DOUBLE_EQ(timeline.time(), 0.0);
  EXPECT_EQ(timeline.index(), 0u);
  timeline.seek(100.0);
  EXPECT_DOUBLE_EQ(timeline.time(), 7.999);
  EXPECT_EQ(timeline.index(), 7999u);
  timeline.seek(-kInf);
  EXPECT_DOUBLE_EQ(timeline.time(), 0.0);
  timeline.seek(4.0);
  timeline.seek(kNaN);
  EXPECT_DOUBLE_EQ(timeline.time(), 4.0);
  EXPECT_EQ(timeline.index(), 4000u);
}

TEST(ReviewTimeline, SeekFractionMapsTheSliderOntoTheSpan) {
  ReviewTimeline timeline({10.0, 11.0, 12.0, 14.0});
  timeline.seekFraction(0.5);
  EXPECT_DOUBLE_EQ(timeline.time(), 12.0);
  EXPECT_EQ(timeline.index(), 2u);
  EXPECT_DOUBLE_EQ(timeline.fraction(), 0.5);
  timeline.seekFraction(0.2);
  EXPECT_DOUBLE_EQ(timeline.time(), 10.8);
  EXPECT_EQ(timeline.index(), 0u);
  timeline.seekFraction(1.0);
  EXPECT_DOUBLE_EQ(timeline.time(), 14.0);
  EXPECT_EQ(timeline.index(), 3u);
  EXPECT_DOUBLE_EQ(timeline.fraction(), 1.0);
  timeline.seekFraction(-0.5);
  EXPECT_DOUBLE_EQ(timeline.time(), 10.0);
  timeline.seekFraction(7.0);
  EXPECT_DOUBLE_EQ(timeline.time(), 14.0);
  timeline.seekFraction(kNaN);
  EXPECT_DOUBLE_EQ(timeline.time(), 14.0);
}

TEST(ReviewTimeline, StepsBySamplesAndStopsAtTheEnds) {
  const std::vector<double> times = kiloHertzTimes();
  ReviewTimeline timeline(times);
  timeline.seek(2.5004);
  timeline.step(1);
  EXPECT_EQ(timeline.index(), 2501u);
  EXPECT_DOUBLE_EQ(timeline.time(), times[2501]);
  timeline.step(-10);
  EXPECT_EQ(timeline.index(), 2491u);
  EXPECT_DOUBLE_EQ(timeline.time(), times[2491]);
  timeline.step(-5000);
  EXPECT_EQ(timeline.index(), 0u);
  EXPECT_DOUBLE_EQ(timeline.time(), 0.0);
  timeline.step(-1);
  EXPECT_EQ(timeline.index(), 0u);
  timeline.step(1'000'000);
  EXPECT_EQ(timeline.index(), 7999u);
  EXPECT_DOUBLE_EQ(timeline.time(), 7.999);
  timeline.step(1);
  EXPECT_EQ(timeline.index(), 7999u);
  timeline.step(0);
  EXPECT_EQ(timeline.index(), 7999u);
  EXPECT_DOUBLE_EQ(timeline.time(), 7.999);
}

TEST(ReviewTimeline, AdvanceAtSpeedTwoForHalfASecondMovesOneSecond) {
  ReviewTimeline timeline(kiloHertzTimes());
  timeline.seek(1.0);
  timeline.setSpeed(2.0);
  timeline.advance(0.5);  // paused: no motion
  EXPECT_DOUBLE_EQ(timeline.time(), 1.0);
  timeline.play();
  timeline.advance(0.5);
  EXPECT_DOUBLE_EQ(timeline.time(), 2.0);
  EXPECT_EQ(timeline.index(), 2000u);
  EXPECT_TRUE(timeline.playing());
  timeline.advance(-1.0);
  timeline.advance(kNaN);
  EXPECT_DOUBLE_EQ(timeline.time(), 2.0);
}

TEST(ReviewTimeline, PlayingToTheEndPausesExactlyAtTheEnd) {
  ReviewTimeline timeline(kiloHertzTimes());
  timeline.seek(7.0);
  timeline.play();
  timeline.advance(0.75);
  EXPECT_TRUE(timeline.playing());
  EXPECT_DOUBLE_EQ(timeline.time(), 7.75);
  timeline.advance(0.75);
  EXPECT_FALSE(timeline.playing());
  EXPECT_EQ(timeline.time(), timeline.end());
  EXPECT_EQ(timeline.index(), 7999u);
  EXPECT_DOUBLE_EQ(timeline.fraction(), 1.0);
  // Playing again from the end starts over.
  timeline.togglePlay();
  EXPECT_TRUE(timeline.playing());
  EXPECT_DOUBLE_EQ(timeline.time(), 0.0);
  timeline.togglePlay();
  EXPECT_FALSE(timeline.playing());
}

TEST(ReviewTimeline, SpeedClampsBetweenASixteenthAndSixteen) {
  ReviewTimeline timeline(kiloHertzTimes());
  timeline.setSpeed(100.0);
  EXPECT_DOUBLE_EQ(timeline.speed(), 16.0);
  timeline.setSpeed(0.0);
  EXPECT_DOUBLE_EQ(timeline.speed(), 1.0 / 16.0);
  timeline.setSpeed(-4.0);
  EXPECT_DOUBLE_EQ(timeline.speed(), 1.0 / 16.0);
  timeline.setSpeed(0.5);
  timeline.setSpeed(kNaN);
  timeline.setSpeed(kInf);
  EXPECT_DOUBLE_EQ(timeline.speed(), 0.5);
  timeline.faster();
  EXPECT_DOUBLE_EQ(timeline.speed(), 1.0);
  for (int i = 0; i < 10; ++i) timeline.faster();
  EXPECT_DOUBLE_EQ(timeline.speed(), 16.0);
  timeline.slower();
  EXPECT_DOUBLE_EQ(timeline.speed(), 8.0);
  for (int i = 0; i < 10; ++i) timeline.slower();
  EXPECT_DOUBLE_EQ(timeline.speed(), 1.0 / 16.0);
}

TEST(ReviewTimeline, DuplicateTimesIndexTheLastOfTheEquals) {
  //                 0    1    2    3    4    5
  ReviewTimeline timeline({0.0, 1.0, 1.0, 1.0, 2.0, 2.0});
  timeline.seek(1.0);
  EXPECT_EQ(timeline.index(), 3u);
  timeline.seek(1.5);
  EXPECT_EQ(timeline.index(), 3u);
  timeline.seek(2.0);
  EXPECT_EQ(timeline.index(), 5u);
  timeline.seek(0.5);
  EXPECT_EQ(timeline.index(), 0u);
  // Stepping goes through the run of equals instead of sticking in it.
  timeline.step(1);
  EXPECT_DOUBLE_EQ(timeline.time(), 1.0);
  EXPECT_EQ(timeline.index(), 3u);
  timeline.step(1);
  EXPECT_DOUBLE_EQ(timeline.time(), 2.0);
  EXPECT_EQ(timeline.index(), 5u);
  timeline.step(-1);
  EXPECT_DOUBLE_EQ(timeline.time(), 1.0);
  EXPECT_EQ(timeline.index(), 3u);
  timeline.step(-1);
  EXPECT_DOUBLE_EQ(timeline.time(), 0.0);
  EXPECT_EQ(timeline.index(), 0u);
}

TEST(ReviewTimeline, ASingleSampleIsItsOwnStartAndEnd) {
  ReviewTimeline timeline({3.0});
  EXPECT_DOUBLE_EQ(timeline.start(), 3.0);
  EXPECT_DOUBLE_EQ(timeline.end(), 3.0);
  EXPECT_DOUBLE_EQ(timeline.fraction(), 0.0);
  timeline.seekFraction(0.7);
  EXPECT_DOUBLE_EQ(timeline.time(), 3.0);
  timeline.play();
  timeline.advance(0.1);
  EXPECT_FALSE(timeline.playing());
  EXPECT_DOUBLE_EQ(timeline.time(), 3.0);
  EXPECT_EQ(timeline.index(), 0u);
}

TEST(ReviewTimeline, InvalidTimesThrow) {
  EXPECT_THROW(ReviewTimeline({}), std::invalid_argument);
  EXPECT_THROW(ReviewTimeline({0.0, 2.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(ReviewTimeline({0.0, kNaN, 1.0}), std::invalid_argument);
  EXPECT_THROW(ReviewTimeline({0.0, 1.0, kInf}), std::invalid_argument);
  EXPECT_THROW(ReviewTimeline({-kInf, 1.0}), std::invalid_argument);
  try {
    ReviewTimeline({0.0, 2.0, 1.0});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 2"), std::string::npos) << e.what();
  }
}

}  // namespace palpa::ui
