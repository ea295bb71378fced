// The paper's large-triangle problem (sec. 4) on real meshes: `liver.obj` (274 triangles, in
// cm) and `SimpleThinCube.obj` (a thin box of 12 triangles). Grasped and pulled, they must
// deform without flipped triangles and without the tent that an unsubdivided triangle makes.
#include <gtest/gtest.h>

#include <filesystem>

#include "palpa/core/grasp.h"
#include "palpa/core/surface_model.h"
#include "palpa/organs/mesh_loader.h"
#include "surface_metrics.h"

namespace palpa {
namespace {

namespace fs = std::filesystem;

struct Result {
  double chordError = 0.0;  // [mm]
  int flipped = 0;
  core::SurfaceAttach attach;
  double lift = 0.0;  // how far the highest moved vertex rose [mm]
};

// Grasps at the top of the mesh (largest y for the plate, z for the liver) and pulls 8 mm
// outward with 10 mm cells.
Result pullAtTop(const core::TriangleMesh& mesh, int upAxis, bool subdivide) {
  const core::MeshBvh bvh(mesh);
  core::GraspSettings settings;
  settings.lattice.cellSize_mm = 10.0;
  settings.lattice.cells = 4;
  core::Grasp grasp(bvh, settings);
  Eigen::Vector3d probe = mesh.bounds().center();
  probe[upAxis] = mesh.bounds().max()[upAxis] + 50.0;
  core::Pose tip;
  tip.position = bvh.closestPoint(probe).point + Eigen::Vector3d::Unit(upAxis);
  const core::GraspStart start = grasp.begin(tip);
  EXPECT_EQ(start.status, core::GraspStatus::Started);
  core::SurfaceModel surface(mesh);
  Result result;
  result.attach =
      surface.attach(grasp.lattice(), start.build.marked, core::Interpolant::Coons, subdivide);
  for (int tick = 1; tick <= 1000; ++tick) {
    core::Pose p = tip;
    p.position[upAxis] += 8.0 * std::min(tick, 500) / 500.0;
    grasp.step(p);
  }
  core::LatticeSnapshot snapshot;
  snapshot.positions = grasp.lattice().restPositions;
  grasp.snapshot(snapshot);
  surface.update(snapshot);
  // Triangles with a corner outside the lattice (at the region's edge) do not claim to
  // follow it, so only the others count here.
  result.chordError = test::largestChordError(grasp.lattice(), surface, true);
  result.flipped = test::flippedTriangles(surface);
  for (const int v : surface.movedVertices()) {
    result.lift =
        std::max(result.lift, surface.positions()(upAxis, v) - surface.mesh().vertex(v)[upAxis]);
  }
  return result;
}

void expectSmooth(const std::string& file, double scale, int upAxis) {
  const fs::path path = fs::path(PALPA_SHARED_DIR) / "meshes" / file;
  if (!fs::exists(path))
    GTEST_SKIP() << "no " << path << " (../shared is absent in a user's clone)";
  const core::TriangleMesh mesh = organs::loadMesh(path.string(), scale);
  const Result plain = pullAtTop(mesh, upAxis, false);
  const Result split = pullAtTop(mesh, upAxis, true);
  EXPECT_GT(split.attach.subdividedTriangles, 20) << file;
  EXPECT_EQ(split.flipped, 0) << file;
  EXPECT_GT(split.lift, 5.0) << file;  // the grasped surface follows the 8 mm pull
  // Unsubdivided, too few vertices lie in the region to follow the lattice: the surface
  // either does not move or stands up in flat facets far from the lattice's field.
  EXPECT_TRUE(plain.lift < 1.0 || plain.chordError > 4.0 * split.chordError)
      << file << ": lift " << plain.lift << " mm, tent " << plain.chordError << " mm vs "
      << split.chordError << " mm";
  EXPECT_LT(split.chordError, 1.0) << file;
}

TEST(SurfaceOnSharedMeshes, CoarseLiverDeformsSmoothly) {
  expectSmooth("liver.obj", 10.0, 2);
}

TEST(SurfaceOnSharedMeshes, ThinBoxDeformsSmoothly) {
  expectSmooth("SimpleThinCube.obj", 10.0, 1);
}

}  // namespace
}  // namespace palpa
