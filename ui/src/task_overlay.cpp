#include "task_overlay.h"

#include <vtkCellArray.h>
#include <vtkConeSource.h>
#include <vtkMatrix4x4.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkSphereSource.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace palpa::ui {
namespace {

constexpr int kRingSegments = 48;
constexpr int kPathSegments = 40;

// A unit vector at right angles to n.
Eigen::Vector3d perpendicular(const Eigen::Vector3d& n) {
  const Eigen::Vector3d helper =
      std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return n.cross(helper).normalized();
}

void polyline(vtkPolyData* line, vtkPoints* points, int count, bool closed) {
  vtkNew<vtkCellArray> cells;
  cells->InsertNextCell(closed ? count + 1 : count);
  for (int i = 0; i < count; ++i) cells->InsertCellPoint(i);
  if (closed) cells->InsertCellPoint(0);
  line->SetPoints(points);
  line->SetLines(cells);
  line->Modified();
}

void lineActor(vtkActor* actor, vtkPolyData* line, double r, double g, double b, double width) {
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(line);
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(r, g, b);
  actor->GetProperty()->SetLineWidth(width);
  actor->GetProperty()->LightingOff();
}

// A cone at `at` pointing along `axis`: the head of an arrow, `size` [mm] long.
void placeHead(vtkActor* head, const Eigen::Vector3d& at, const Eigen::Vector3d& axis,
               double size) {
  // The cone source points along +x, centred on the origin.
  const Eigen::Vector3d x = axis.normalized();
  const Eigen::Vector3d y = perpendicular(x);
  const Eigen::Vector3d z = x.cross(y);
  vtkNew<vtkMatrix4x4> m;
  for (int i = 0; i < 3; ++i) {
    m->SetElement(i, 0, size * x(i));
    m->SetElement(i, 1, size * y(i));
    m->SetElement(i, 2, size * z(i));
    m->SetElement(i, 3, at(i) - 0.5 * size * x(i));
  }
  head->SetUserMatrix(m);
}

// Puts `head` at the end of a path of kPathSegments + 1 points, along its last segment; false
// when that segment has no length (nothing done yet).
bool placeHeadAtEnd(vtkActor* head, vtkPoints* path, double size) {
  double end[3], before[3];
  path->GetPoint(kPathSegments, end);
  path->GetPoint(kPathSegments - 1, before);
  const Eigen::Vector3d tip(end[0], end[1], end[2]);
  const Eigen::Vector3d axis = tip - Eigen::Vector3d(before[0], before[1], before[2]);
  if (!(axis.norm() > 1e-9)) return false;
  placeHead(head, tip, axis, size);
  return true;
}

}  // namespace

TaskOverlay::TaskOverlay(vtkRenderer* overlay) {
  vtkNew<vtkSphereSource> ball;
  ball->SetRadius(1.8);
  ball->SetThetaResolution(16);
  ball->SetPhiResolution(10);
  vtkNew<vtkPolyDataMapper> ballMapper;
  ballMapper->SetInputConnection(ball->GetOutputPort());
  m_marker->SetMapper(ballMapper);
  m_marker->GetProperty()->SetColor(1.0, 0.85, 0.1);
  m_marker->GetProperty()->LightingOff();
  lineActor(m_ring, m_ringLine, 1.0, 0.85, 0.1, 3.0);
  lineActor(m_goal, m_goalLine, 0.92, 0.92, 0.95, 2.0);
  lineActor(m_done, m_doneLine, 0.3, 1.0, 0.4, 6.0);
  vtkNew<vtkConeSource> cone;
  cone->SetResolution(20);
  cone->SetRadius(0.35);
  cone->SetHeight(1.0);
  vtkNew<vtkPolyDataMapper> coneMapper;
  coneMapper->SetInputConnection(cone->GetOutputPort());
  m_goalHead->SetMapper(coneMapper);
  m_goalHead->GetProperty()->SetColor(0.92, 0.92, 0.95);
  m_goalHead->GetProperty()->LightingOff();
  m_doneHead->SetMapper(coneMapper);
  m_doneHead->GetProperty()->SetColor(0.3, 1.0, 0.4);
  m_doneHead->GetProperty()->LightingOff();
  for (vtkActor* a : {m_ring.Get(), m_goal.Get(), m_goalHead.Get(), m_done.Get(), m_doneHead.Get(),
                      m_marker.Get()}) {
    a->VisibilityOff();
    overlay->AddActor(a);
  }
}

void TaskOverlay::path(double fraction, vtkPoints* points, vtkPolyData* line) const {
  const TaskMarker& t = m_task;
  points->SetNumberOfPoints(kPathSegments + 1);
  for (int i = 0; i <= kPathSegments; ++i) {
    const double s = fraction * i / kPathSegments;
    Eigen::Vector3d p;
    if (t.shape == TaskShape::Arrow) {
      p = t.target_mm + s * t.distance_mm * t.direction;
    } else {
      // The arc: a point on the ring turned by s times the angle about the axis.
      const Eigen::Vector3d start = 0.8 * t.tolerance_mm * perpendicular(t.direction);
      p = t.target_mm + Eigen::AngleAxisd(s * t.angle_rad, t.direction) * start;
    }
    points->SetPoint(i, p.x(), p.y(), p.z());
  }
  points->Modified();
  polyline(line, points, kPathSegments + 1, false);
}

void TaskOverlay::set(const TaskMarker* task) {
  m_shown = task != nullptr;
  for (vtkActor* a : {m_ring.Get(), m_goal.Get(), m_goalHead.Get(), m_marker.Get()})
    a->SetVisibility(m_shown ? 1 : 0);
  m_done->VisibilityOff();
  m_doneHead->VisibilityOff();
  if (!m_shown) return;
  m_task = *task;
  m_task.normal.normalize();
  m_task.direction.normalize();
  const Eigen::Vector3d& c = m_task.target_mm;
  m_marker->SetPosition(c.x(), c.y(), c.z());
  const Eigen::Vector3d u = perpendicular(m_task.normal);
  const Eigen::Vector3d v = m_task.normal.cross(u);
  m_ringPoints->SetNumberOfPoints(kRingSegments);
  for (int i = 0; i < kRingSegments; ++i) {
    const double a = 2.0 * 3.14159265358979323846 * i / kRingSegments;
    const Eigen::Vector3d p = c + m_task.tolerance_mm * (std::cos(a) * u + std::sin(a) * v);
    m_ringPoints->SetPoint(i, p.x(), p.y(), p.z());
  }
  m_ringPoints->Modified();
  polyline(m_ringLine, m_ringPoints, kRingSegments, true);
  path(1.0, m_goalPoints, m_goalLine);
  m_goalHead->SetVisibility(placeHeadAtEnd(m_goalHead, m_goalPoints, 5.0) ? 1 : 0);
}

void TaskOverlay::setProgress(double progress) {
  if (!m_shown || !std::isfinite(progress) || progress <= 0.0) {
    m_done->VisibilityOff();
    m_doneHead->VisibilityOff();
    return;
  }
  path(std::min(progress, 1.0), m_donePoints, m_doneLine);
  m_done->VisibilityOn();
  m_doneHead->SetVisibility(placeHeadAtEnd(m_doneHead, m_donePoints, 6.0) ? 1 : 0);
}

}  // namespace palpa::ui
