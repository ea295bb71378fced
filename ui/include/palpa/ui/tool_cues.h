#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>

#include "palpa/core/triangle_mesh.h"

namespace palpa::ui {

// What the view shows of where the tool is relative to the organ, so that depth reads at a
// glance on a flat screen: the tip's distance to the surface, whether that is within the
// grasp's capture distance, and where the tip's shadow falls from a light straight above
// (world -z: the organs' +z is up, and the trainer's camera keeps it up).
struct ToolCues {
  double distance_mm = std::numeric_limits<double>::quiet_NaN();  // tip to the surface
  bool inReach = false;  // distance_mm <= the capture distance: a grasp would take
  bool shadow = false;   // the shadow falls on the organ
  Eigen::Vector3d shadowPoint = Eigen::Vector3d::Zero();     // [mm], on the surface
  Eigen::Vector3d shadowNormal = Eigen::Vector3d::UnitZ();   // unit, of the triangle hit
  Eigen::Vector3d closestPoint = Eigen::Vector3d::Zero();    // [mm]
  Eigen::Vector3d closestNormal = Eigen::Vector3d::UnitZ();  // unit, outward
};

// Finds the cues on the organ at rest, through a VTK cell locator built once: the view's
// cues while the tool is free, when the organ is at rest or relaxing back to it.
class ToolCueFinder {
 public:
  ToolCueFinder(const core::TriangleMesh& mesh, double captureDistance_mm);
  ~ToolCueFinder();
  ToolCueFinder(const ToolCueFinder&) = delete;
  ToolCueFinder& operator=(const ToolCueFinder&) = delete;

  ToolCues find(const Eigen::Vector3d& tip_mm) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
  double m_capture_mm;
};

}  // namespace palpa::ui
