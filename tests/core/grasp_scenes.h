#pragma once

#include <Eigen/Geometry>

#include "palpa/core/grasp.h"
#include "palpa/core/procedural_shapes.h"

namespace palpa::test {

// The paper's cube (edge 100 mm) grasped at the centre of its top face, with a 4^3 region of
// 10 mm cells and a 15 mm finger reach, liver-like unless told otherwise.
struct CubeTopScene {
  explicit CubeTopScene(double youngsModulus_kPa = 5.0, int cells = 4, double cellSize = 10.0)
      : mesh(core::makeCube(100.0, 10)),
        bvh(mesh),
        grasp(bvh, settingsFor(youngsModulus_kPa, cells, cellSize)) {
    tip.position = Eigen::Vector3d(0, 0, 51);
    start = grasp.begin(tip);
  }

  static core::GraspSettings settingsFor(double E, int cells, double cellSize) {
    core::GraspSettings s;
    s.youngsModulus_kPa = E;
    s.lattice.cells = cells;
    s.lattice.cellSize_mm = cellSize;
    s.r0_mm = 15.0;
    return s;
  }

  // The tip displaced by d [mm] and turned by angle [rad] about axis.
  core::Pose moved(const Eigen::Vector3d& d, double angle = 0.0,
                   const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ()) const {
    core::Pose p = tip;
    p.position += d;
    p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis)) * tip.orientation;
    return p;
  }

  core::TriangleMesh mesh;
  core::MeshBvh bvh;
  core::Grasp grasp;
  core::Pose tip;
  core::GraspStart start;
};

// The built-in sphere as `palpa simulate --organ sphere` grasps it: the tissue model (the
// default 5 mm jaw, a graded lattice glued below z = -40, nu 0.45), grasped on top.
struct TissueSphereScene {
  TissueSphereScene() : mesh(core::makeSphere(45.0, 24)), bvh(mesh) {
    core::applyModel(core::GraspModel::Tissue, core::kTissuePoissonRatio, settings);
    settings.support = {true, -40.0};
    tip.position = Eigen::Vector3d(0, 0, 45);
  }
  core::TriangleMesh mesh;
  core::MeshBvh bvh;
  core::GraspSettings settings;
  core::Pose tip;
};

}  // namespace palpa::test
