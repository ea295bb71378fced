#include "palpa/ui/tool_cues.h"

#include <vtkCellArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStaticCellLocator.h>

#include <cmath>

namespace palpa::ui {

struct ToolCueFinder::Impl {
  vtkNew<vtkPolyData> surface;
  vtkNew<vtkStaticCellLocator> locator;
  Eigen::Matrix3Xd normals;  // 3 x #triangles, unit
  double reach_mm = 0.0;     // the shadow ray's length: the organ's box diagonal and more
};

ToolCueFinder::ToolCueFinder(const core::TriangleMesh& mesh, double captureDistance_mm)
    : m_impl(std::make_unique<Impl>()), m_capture_mm(captureDistance_mm) {
  Impl& c = *m_impl;
  const Eigen::Matrix3Xd& x = mesh.positions();
  const Eigen::Matrix3Xi& t = mesh.triangles();
  vtkNew<vtkPoints> points;
  points->SetNumberOfPoints(x.cols());
  for (Eigen::Index i = 0; i < x.cols(); ++i) points->SetPoint(i, x(0, i), x(1, i), x(2, i));
  vtkNew<vtkCellArray> polys;
  c.normals.resize(3, t.cols());
  for (Eigen::Index k = 0; k < t.cols(); ++k) {
    const vtkIdType ids[3] = {t(0, k), t(1, k), t(2, k)};
    polys->InsertNextCell(3, ids);
    const Eigen::Vector3d n =
        (x.col(t(1, k)) - x.col(t(0, k))).cross(x.col(t(2, k)) - x.col(t(0, k)));
    c.normals.col(k) = n.norm() > 0.0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
  }
  c.surface->SetPoints(points);
  c.surface->SetPolys(polys);
  c.locator->SetDataSet(c.surface);
  c.locator->BuildLocator();
  c.reach_mm = 2.0 * (x.rowwise().maxCoeff() - x.rowwise().minCoeff()).norm() + 1.0;
}

ToolCueFinder::~ToolCueFinder() = default;

ToolCues ToolCueFinder::find(const Eigen::Vector3d& tip) const {
  ToolCues cues;
  if (!tip.allFinite()) return cues;
  Impl& c = *m_impl;
  double p[3] = {tip.x(), tip.y(), tip.z()}, closest[3];
  vtkIdType cell = -1;
  int sub = 0;
  double distance2 = 0.0;
  c.locator->FindClosestPoint(p, closest, cell, sub, distance2);
  if (cell < 0) return cues;
  cues.distance_mm = std::sqrt(distance2);
  cues.closestPoint = Eigen::Vector3d(closest[0], closest[1], closest[2]);
  cues.closestNormal = c.normals.col(cell);
  cues.inReach = cues.distance_mm <= m_capture_mm;
  // The shadow: the first surface straight below the tip.
  double below[3] = {p[0], p[1], p[2] - c.reach_mm}, hit[3], pcoords[3], t = 0.0;
  vtkIdType hitCell = -1;
  if (c.locator->IntersectWithLine(p, below, 1e-6, t, hit, pcoords, sub, hitCell) != 0 &&
      hitCell >= 0) {
    cues.shadow = true;
    cues.shadowPoint = Eigen::Vector3d(hit[0], hit[1], hit[2]);
    Eigen::Vector3d n = c.normals.col(hitCell);
    if (n.z() < 0.0) n = -n;  // the lit side faces the light
    cues.shadowNormal = n;
  }
  return cues;
}

}  // namespace palpa::ui
