#include "view_options.h"

#include <cstdio>
#include <stdexcept>

#include "palpa/ui/stereo_mode.h"

namespace palpa::app {

void addViewOptions(CLI::App* cmd, ViewFlags& flags) {
  cmd->add_option("--size", flags.size, "window or image size in pixels, WxH")
      ->default_str("1280x1024");
  cmd->add_option("--stereo", flags.stereo,
                  "off, crystaleyes (quad-buffer, falls back to anaglyph), anaglyph, interlaced "
                  "or side-by-side")
      ->default_str("off");
  cmd->add_flag(
      "--lattice,!--no-lattice", flags.lattice,
      "draw the lattice's cells over the organ (l toggles it in a window); off by default");
}

ui::ViewOptions viewOptions(const ViewFlags& flags) {
  ui::ViewOptions o;
  int w = 0, h = 0;
  char extra = 0;
  if (std::sscanf(flags.size.c_str(), "%dx%d%c", &w, &h, &extra) != 2 || w < 16 || h < 16 ||
      w > 8192 || h > 8192) {
    throw std::invalid_argument("--size " + flags.size +
                                ": give WIDTHxHEIGHT in pixels, 16 to 8192, e.g. 1280x1024");
  }
  o.width = w;
  o.height = h;
  try {
    o.stereo = ui::parseStereoMode(flags.stereo);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--stereo: ") + e.what());
  }
  return o;
}

}  // namespace palpa::app
