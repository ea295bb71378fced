#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "palpa/ui/organ_view.h"

namespace palpa::app {

// --size WxH, --stereo MODE and --lattice: how the views draw.
struct ViewFlags {
  std::string size = "1280x1024";
  std::string stereo = "off";
  bool lattice = false;  // the overlay of the lattice's cells, for instructors and developers
};
void addViewOptions(CLI::App* cmd, ViewFlags& flags);
// Throws std::invalid_argument naming the bad flag and what it takes.
ui::ViewOptions viewOptions(const ViewFlags& flags);

}  // namespace palpa::app
