#pragma once

#include <vtkActor2D.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkTextActor.h>

class vtkRenderer;

namespace palpa::ui {

// The tissue's force against the scenario's safe force, as a bar at the bottom left of the
// view: full scale twice the safe force, a white tick at the safe force, the fill green under
// it and red over it.
class ForceBar {
 public:
  ForceBar(vtkRenderer* renderer, int fontSize);
  // NaN safe force hides the bar.
  void set(double force_N, double safe_N);

  // The bar's box in normalised viewport coordinates.
  static constexpr double kLeft = 0.02, kRight = 0.34, kBottom = 0.03, kTop = 0.06;

 private:
  vtkNew<vtkPoints> m_fillPoints;
  vtkNew<vtkPolyData> m_fill;
  vtkNew<vtkActor2D> m_back, m_fillActor, m_tick;
  vtkNew<vtkTextActor> m_label;
};

}  // namespace palpa::ui
