#pragma once

#include <string>
#include <vector>

namespace palpa::ui {

struct PlotSeries {
  std::string name;
  std::vector<double> x, y;  // same lengths; NaN points are left out
  bool points = false;       // markers instead of a line
};

// An XY plot for the reports: titles, optional log axes, one or more series.
struct PlotSpec {
  std::string title;
  std::string xTitle, yTitle;  // with units, e.g. "step [us]"
  bool logX = false, logY = false;
  int width = 900, height = 560;  // [pixels]
  std::vector<PlotSeries> series;
};

// Renders the plot offscreen (VTK charts) and writes it as a PNG. Throws LoadError naming the
// path when it cannot be written, std::invalid_argument for mismatched series, and
// std::runtime_error when there is no X display.
void writePlotImage(const PlotSpec& plot, const std::string& pngPath);

}  // namespace palpa::ui
