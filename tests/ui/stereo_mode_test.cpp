#include "palpa/ui/stereo_mode.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace palpa::ui {

TEST(StereoMode, NamesRoundTrip) {
  for (StereoMode m : {StereoMode::Off, StereoMode::CrystalEyes, StereoMode::Anaglyph,
                       StereoMode::Interlaced, StereoMode::SideBySide}) {
    EXPECT_EQ(parseStereoMode(stereoModeName(m)), m);
  }
}

TEST(StereoMode, UnknownNameNamesTheChoices) {
  try {
    parseStereoMode("3d");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'3d'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("side-by-side"), std::string::npos);
  }
}

}  // namespace palpa::ui
