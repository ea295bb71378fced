#include "force_bar.h"

#include <vtkCellArray.h>
#include <vtkCoordinate.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkProperty2D.h>
#include <vtkRenderer.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace palpa::ui {
namespace {

// A quad [x0, x1] x [y0, y1] in normalised viewport coordinates.
void setQuad(vtkPoints* points, double x0, double x1, double y0, double y1) {
  points->SetNumberOfPoints(4);
  points->SetPoint(0, x0, y0, 0.0);
  points->SetPoint(1, x1, y0, 0.0);
  points->SetPoint(2, x1, y1, 0.0);
  points->SetPoint(3, x0, y1, 0.0);
  points->Modified();
}

void quadActor(vtkActor2D* actor, vtkPolyData* quad, vtkPoints* points, double r, double g,
               double b) {
  vtkNew<vtkCellArray> cells;
  const vtkIdType ids[4] = {0, 1, 2, 3};
  cells->InsertNextCell(4, ids);
  quad->SetPoints(points);
  quad->SetPolys(cells);
  vtkNew<vtkCoordinate> normalised;
  normalised->SetCoordinateSystemToNormalizedViewport();
  vtkNew<vtkPolyDataMapper2D> mapper;
  mapper->SetInputData(quad);
  mapper->SetTransformCoordinate(normalised);
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(r, g, b);
}

}  // namespace

ForceBar::ForceBar(vtkRenderer* renderer, int fontSize) {
  vtkNew<vtkPoints> backPoints, tickPoints;
  vtkNew<vtkPolyData> back, tick;
  setQuad(backPoints, kLeft, kRight, kBottom, kTop);
  quadActor(m_back, back, backPoints, 0.18, 0.19, 0.22);
  setQuad(m_fillPoints, kLeft, kLeft, kBottom, kTop);
  quadActor(m_fillActor, m_fill, m_fillPoints, 0.3, 0.85, 0.35);
  const double middle = 0.5 * (kLeft + kRight);
  setQuad(tickPoints, middle - 0.002, middle + 0.002, kBottom - 0.008, kTop + 0.008);
  quadActor(m_tick, tick, tickPoints, 0.95, 0.95, 0.95);
  m_label->GetTextProperty()->SetFontFamilyToCourier();
  m_label->GetTextProperty()->SetFontSize(fontSize);
  m_label->GetTextProperty()->SetColor(0.95, 0.95, 0.95);
  m_label->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  m_label->SetPosition(kLeft, kTop + 0.012);
  for (vtkActor2D* a : {m_back.Get(), m_fillActor.Get(), m_tick.Get()}) {
    a->VisibilityOff();
    renderer->AddViewProp(a);
  }
  m_label->VisibilityOff();
  renderer->AddViewProp(m_label);
}

void ForceBar::set(double force_N, double safe_N) {
  const bool shown = std::isfinite(safe_N) && safe_N > 0.0;
  for (vtkActor2D* a : {m_back.Get(), m_fillActor.Get(), m_tick.Get()})
    a->SetVisibility(shown ? 1 : 0);
  m_label->SetVisibility(shown ? 1 : 0);
  if (!shown) return;
  const double force = std::isfinite(force_N) ? std::max(0.0, force_N) : 0.0;
  const bool over = force > safe_N;
  const double share = std::min(1.0, force / (2.0 * safe_N));
  setQuad(m_fillPoints, kLeft, kLeft + share * (kRight - kLeft), kBottom, kTop);
  m_fill->Modified();
  if (over) {
    m_fillActor->GetProperty()->SetColor(0.95, 0.2, 0.15);
  } else {
    m_fillActor->GetProperty()->SetColor(0.3, 0.85, 0.35);
  }
  char text[96];
  std::snprintf(text, sizeof text, "tissue %.2f N   safe %.1f N%s", force, safe_N,
                over ? "   TOO HARD" : "");
  m_label->SetInput(text);
  m_label->GetTextProperty()->SetColor(over ? 1.0 : 0.95, over ? 0.35 : 0.95, over ? 0.3 : 0.95);
}

}  // namespace palpa::ui
