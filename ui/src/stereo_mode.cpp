#include "palpa/ui/stereo_mode.h"

#include <array>
#include <stdexcept>
#include <utility>

namespace palpa::ui {
namespace {

constexpr std::array<std::pair<StereoMode, const char*>, 5> kNames{{
    {StereoMode::Off, "off"},
    {StereoMode::CrystalEyes, "crystaleyes"},
    {StereoMode::Anaglyph, "anaglyph"},
    {StereoMode::Interlaced, "interlaced"},
    {StereoMode::SideBySide, "side-by-side"},
}};

}  // namespace

StereoMode parseStereoMode(std::string_view name) {
  for (const auto& [mode, text] : kNames) {
    if (name == text) return mode;
  }
  throw std::invalid_argument("unknown stereo mode '" + std::string(name) +
                              "' (choose off, crystaleyes, anaglyph, interlaced or side-by-side)");
}

const char* stereoModeName(StereoMode mode) noexcept {
  for (const auto& [m, text] : kNames) {
    if (m == mode) return text;
  }
  return "off";
}

}  // namespace palpa::ui
