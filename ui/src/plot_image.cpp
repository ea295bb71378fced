#include "palpa/ui/plot_image.h"

#include <vtkAxis.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>

#include <array>
#include <cmath>
#include <stdexcept>

#include "palpa/ui/organ_view.h"
#include "window_png.h"

namespace palpa::ui {
namespace {

// Distinct colours for up to eight series, then they repeat.
constexpr std::array<std::array<unsigned char, 3>, 8> kColours{{{31, 119, 180},
                                                                {214, 39, 40},
                                                                {44, 160, 44},
                                                                {255, 127, 14},
                                                                {148, 103, 189},
                                                                {140, 86, 75},
                                                                {227, 119, 194},
                                                                {23, 190, 207}}};

}  // namespace

void writePlotImage(const PlotSpec& plot, const std::string& pngPath) {
  for (const PlotSeries& s : plot.series) {
    if (s.x.size() != s.y.size()) {
      throw std::invalid_argument("plot '" + plot.title + "': series '" + s.name + "' has " +
                                  std::to_string(s.x.size()) + " x and " +
                                  std::to_string(s.y.size()) + " y values");
    }
  }
  checkWritable(pngPath);
  requireDisplay();

  vtkNew<vtkContextView> view;
  view->GetRenderWindow()->SetOffScreenRendering(1);
  view->GetRenderWindow()->SetSize(plot.width, plot.height);
  view->GetRenderer()->SetBackground(1.0, 1.0, 1.0);
  vtkNew<vtkChartXY> chart;
  view->GetScene()->AddItem(chart);
  chart->SetTitle(plot.title);
  chart->GetTitleProperties()->SetFontSize(16);
  chart->SetShowLegend(true);
  chart->GetLegend()->SetHorizontalAlignment(vtkChartLegend::RIGHT);
  chart->GetLegend()->SetVerticalAlignment(vtkChartLegend::TOP);
  chart->GetAxis(vtkAxis::BOTTOM)->SetTitle(plot.xTitle);
  chart->GetAxis(vtkAxis::LEFT)->SetTitle(plot.yTitle);
  chart->GetAxis(vtkAxis::BOTTOM)->SetLogScale(plot.logX);
  chart->GetAxis(vtkAxis::LEFT)->SetLogScale(plot.logY);
  std::size_t k = 0;
  for (const PlotSeries& s : plot.series) {
    vtkNew<vtkTable> table;
    vtkNew<vtkDoubleArray> x, y;
    x->SetName("x");
    y->SetName(s.name.c_str());
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      // A log axis cannot show values <= 0: they are left out like NaN.
      const bool drop = !std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) ||
                        (plot.logX && s.x[i] <= 0.0) || (plot.logY && s.y[i] <= 0.0);
      if (drop) continue;
      x->InsertNextValue(s.x[i]);
      y->InsertNextValue(s.y[i]);
    }
    table->AddColumn(x);
    table->AddColumn(y);
    vtkPlot* line = chart->AddPlot(s.points ? vtkChart::POINTS : vtkChart::LINE);
    line->SetInputData(table, 0, 1);
    const std::array<unsigned char, 3>& c = kColours[k++ % kColours.size()];
    line->SetColor(c[0], c[1], c[2], 255);
    line->SetWidth(s.points ? 1.0f : 2.0f);
  }
  writeWindowPng(view->GetRenderWindow(), pngPath);
}

}  // namespace palpa::ui
