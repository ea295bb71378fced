#pragma once

#include <string>
#include <string_view>

namespace palpa::ui {

// How the two eyes' views reach the trainee. CrystalEyes is quad-buffered (shutter glasses)
// and needs a display that offers it; the others work on any window and offscreen.
enum class StereoMode { Off, CrystalEyes, Anaglyph, Interlaced, SideBySide };

// "off", "crystaleyes", "anaglyph", "interlaced", "side-by-side"; throws
// std::invalid_argument naming the choices.
StereoMode parseStereoMode(std::string_view name);
const char* stereoModeName(StereoMode mode) noexcept;

}  // namespace palpa::ui
