#include "palpa/core/surface_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "palpa/core/grasp.h"
#include "palpa/core/procedural_shapes.h"
#include "surface_metrics.h"

namespace palpa::core {
namespace {

// The paper's Fig. 12 scene: the sphere of radius 45 mm pulled 20 mm outward at its top,
// with a region ~100 mm across.
struct PullScene {
  PullScene(double cellSize, int cells, int resolution = 32,
            Interpolant interpolant = Interpolant::Coons, bool subdivide = true,
            TriangleMesh shape = makeSphere(45.0, 32), double r0 = 0.0)
      : mesh(resolution > 0 ? makeSphere(45.0, resolution) : std::move(shape)),
        bvh(mesh),
        grasp(bvh, settingsFor(cellSize, cells, r0)),
        surface(mesh) {
    tip.position = top() + Eigen::Vector3d(0, 0, 1);
    start = grasp.begin(tip);
    attach = surface.attach(grasp.lattice(), start.build.marked, interpolant, subdivide);
    snapshot.positions = grasp.lattice().restPositions;
  }

  // r0 = 0: one and a half cells.
  static GraspSettings settingsFor(double cellSize, int cells, double r0) {
    GraspSettings s;
    s.lattice.cellSize_mm = cellSize;
    s.lattice.cells = cells;
    s.r0_mm = r0 > 0.0 ? r0 : 1.5 * cellSize;
    return s;
  }
  Eigen::Vector3d top() const { return Eigen::Vector3d(0, 0, mesh.bounds().max().z()); }

  // Pulls by `distance` mm along +z over `ticks` ms, holds 500 ms, takes the snapshot.
  void drive(double distance, int ticks = 1000) {
    for (int tick = 1; tick <= ticks + 500; ++tick) {
      Pose p = tip;
      p.position.z() += distance * std::min(tick, ticks) / ticks;
      grasp.step(p);
    }
    grasp.snapshot(snapshot);
  }
  // The same, then updates the surface.
  void pull(double distance, int ticks = 1000) {
    drive(distance, ticks);
    surface.update(snapshot);
  }

  TriangleMesh mesh;
  MeshBvh bvh;
  Grasp grasp;
  SurfaceModel surface;
  Pose tip;
  GraspStart start;
  SurfaceAttach attach;
  LatticeSnapshot snapshot;
};

TEST(SurfaceModel, IdentityAtRest) {
  for (const Interpolant kind :
       {Interpolant::Coons, Interpolant::CoonsPaper, Interpolant::Trilinear}) {
    PullScene scene(10.0, 4, 32, kind);
    ASSERT_EQ(scene.start.status, GraspStatus::Started);
    ASSERT_GT(scene.attach.movedVertices, 50);
    scene.surface.update(scene.snapshot);
    const Eigen::Matrix3Xd& rest = scene.surface.mesh().positions();
    EXPECT_LT((scene.surface.positions() - rest).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(SurfaceModel, OnlyTheRegionMoves) {
  PullScene scene(10.0, 4);
  scene.pull(10.0);
  const Eigen::Matrix3Xd& rest = scene.surface.mesh().positions();
  std::vector<std::uint8_t> moved(scene.surface.mesh().vertexCount(), 0);
  for (const int v : scene.surface.movedVertices()) moved[v] = 1;
  double largest = 0.0;
  for (int v = 0; v < scene.surface.mesh().vertexCount(); ++v) {
    const double d = (scene.surface.positions().col(v) - rest.col(v)).norm();
    if (!moved[v]) {
      EXPECT_EQ(d, 0.0);
      continue;
    }
    largest = std::max(largest, d);
    // Nothing outside the region's box is embedded.
    EXPECT_TRUE(scene.grasp.lattice().grid.box().contains(rest.col(v)));
  }
  EXPECT_GT(largest, 8.0);  // the top follows the finger
}

TEST(SurfaceModel, VerticesOnSharedFacesLandTheSameFromEitherCell) {
  PullScene scene(10.0, 4);
  scene.pull(15.0);
  const Lattice& lattice = scene.grasp.lattice();
  std::map<int, int> cellOfGrid;
  for (int c = 0; c < lattice.cellCount(); ++c)
    cellOfGrid[lattice.grid.cellId(lattice.cellGrid[c])] = c;
  int checked = 0;
  // Points on every shared face, on a grid of parameters: compare the two cells' patches.
  for (int c = 0; c < lattice.cellCount(); ++c) {
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3i nb = lattice.cellGrid[c] + Eigen::Vector3i::Unit(axis);
      if (nb.maxCoeff() >= lattice.grid.cells) continue;
      const auto other = cellOfGrid.find(lattice.grid.cellId(nb));
      if (other == cellOfGrid.end()) continue;
      for (double a = 0.0; a <= 1.0; a += 0.25) {
        for (double b = 0.0; b <= 1.0; b += 0.25) {
          Eigen::Vector3d mine = Eigen::Vector3d::Zero(), theirs = Eigen::Vector3d::Zero();
          mine[axis] = 1.0;
          theirs[axis] = 0.0;
          mine[(axis + 1) % 3] = theirs[(axis + 1) % 3] = a;
          mine[(axis + 2) % 3] = theirs[(axis + 2) % 3] = b;
          const Eigen::Vector3d x = scene.surface.evaluate(c, mine);
          const Eigen::Vector3d y = scene.surface.evaluate(other->second, theirs);
          EXPECT_LT((x - y).norm(), 1e-9);
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(SurfaceModel, NoTriangleFlipsUnderATwentyMillimetrePull) {
  for (const auto& [cellSize, cells] : {std::pair{25.0, 4}, std::pair{100.0 / 12.0, 12}}) {
    PullScene scene(cellSize, cells, 48);
    ASSERT_EQ(scene.start.status, GraspStatus::Started);
    scene.pull(20.0);
    EXPECT_EQ(test::flippedTriangles(scene.surface), 0) << cellSize << " mm cells";
    // The grasped point did follow the finger.
    double top = -1e9;
    for (const int v : scene.surface.movedVertices())
      top = std::max(top, scene.surface.positions()(2, v));
    EXPECT_GT(top, 45.0 + 15.0) << cellSize << " mm cells";
  }
}

// The largest change, from rest to pulled, of the dihedral angle at a mesh edge whose two
// triangles lie in different lattice cells [rad]: trilinear patches only meet with C0
// continuity there, so the surface kinks along cell faces.
double largestDihedralJumpAcrossCells(const PullScene& scene) {
  const TriangleMesh& mesh = scene.surface.mesh();
  const Eigen::Matrix3Xd& x = scene.surface.positions();
  const RegionGrid& grid = scene.grasp.lattice().grid;
  auto cellOf = [&](int t) {
    const Eigen::Vector3d c = (mesh.corner(t, 0) + mesh.corner(t, 1) + mesh.corner(t, 2)) / 3.0;
    const Eigen::Vector3d u = (c - grid.origin) / grid.cellSize;
    return Eigen::Vector3i(std::floor(u.x()), std::floor(u.y()), std::floor(u.z()));
  };
  auto normal = [&](int t, bool deformed) {
    const Eigen::Vector3i tri = mesh.triangles().col(t);
    auto p = [&](int c) { return deformed ? Eigen::Vector3d(x.col(tri[c])) : mesh.vertex(tri[c]); };
    return Eigen::Vector3d((p(1) - p(0)).cross(p(2) - p(0)).normalized());
  };
  std::vector<std::uint8_t> moved(mesh.vertexCount(), 0);
  for (const int v : scene.surface.movedVertices()) moved[v] = 1;
  double largest = 0.0;
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.triangles()(c, t), b = mesh.triangles()((c + 1) % 3, t);
      if (!moved[a] || !moved[b]) continue;
      for (const int u : mesh.trianglesOfVertex(a)) {
        if (u <= t) continue;
        const Eigen::Vector3i tri = mesh.triangles().col(u);
        if (tri[0] != b && tri[1] != b && tri[2] != b) continue;
        if (cellOf(t) == cellOf(u)) continue;
        const double rest =
            std::acos(std::clamp(normal(t, false).dot(normal(u, false)), -1.0, 1.0));
        const double now = std::acos(std::clamp(normal(t, true).dot(normal(u, true)), -1.0, 1.0));
        largest = std::max(largest, std::abs(now - rest));
      }
    }
  }
  return largest;
}

TEST(SurfaceModel, CoonsIsSmootherThanTrilinearAcrossCellFaces) {
  PullScene coons(12.5, 8, 64, Interpolant::Coons);
  PullScene linear(12.5, 8, 64, Interpolant::Trilinear);
  coons.pull(15.0);
  linear.pull(15.0);
  const double c = largestDihedralJumpAcrossCells(coons);
  const double l = largestDihedralJumpAcrossCells(linear);
  EXPECT_GT(l, 0.0);
  EXPECT_LT(c, 0.7 * l) << "coons " << c << " rad, trilinear " << l << " rad";
}

TEST(SurfaceModel, LargeTrianglesAreSubdividedSoThatNoTentAppears) {
  // The cube with 2 x 2 quads per face: its top is 8 triangles of 50 mm legs meeting at the
  // centre, far larger than the 10 mm cells. Pulled 10 mm there.
  auto run = [](bool subdivide) {
    PullScene scene(10.0, 4, 0, Interpolant::Coons, subdivide, makeCube(100.0, 2));
    EXPECT_EQ(scene.start.status, GraspStatus::Started);
    scene.pull(10.0);
    EXPECT_EQ(test::flippedTriangles(scene.surface), 0);
    return std::pair{test::largestChordError(scene.grasp.lattice(), scene.surface), scene.attach};
  };
  const auto [tent, plain] = run(false);
  const auto [smooth, split] = run(true);
  EXPECT_EQ(plain.subdividedTriangles, 0);
  EXPECT_GT(split.subdividedTriangles, 50);
  EXPECT_GT(split.movedVertices, 10 * plain.movedVertices);
  // Unsubdivided, the centre vertex lifts 8 flat facets: a tent several mm off the field.
  EXPECT_GT(tent, 2.0);
  EXPECT_LT(smooth, 0.25 * tent) << "tent " << tent << " mm, subdivided " << smooth << " mm";
}

TEST(SurfaceModel, ASecondGraspOnTheSubdividedCubeIsTheSurfaceOfThatGraspAlone) {
  // The cube with 2 x 2 quads per face, whose top the first grasp subdivides (its 50 mm
  // triangles against 10 mm cells). The second grasp, overlapping it, marks triangles by
  // their ids in the cube as its BVH knows it, not in the subdivided mesh.
  const TriangleMesh cube = makeCube(100.0, 2);
  const MeshBvh bvh(cube);
  const GraspSettings settings = PullScene::settingsFor(10.0, 4, 0.0);
  const double top = cube.bounds().max().z();
  // Grasps at `at` (1 mm above the top), pulls 8 mm up over 300 ms, holds 200 ms.
  auto pull = [&](SurfaceModel& surface, const Eigen::Vector3d& at) {
    Grasp grasp(bvh, settings);
    Pose tip;
    tip.position = at;
    const GraspStart start = grasp.begin(tip);
    EXPECT_EQ(start.status, GraspStatus::Started);
    const SurfaceAttach attached =
        surface.attach(grasp.lattice(), start.build.marked, Interpolant::Coons);
    for (int tick = 1; tick <= 500; ++tick) {
      Pose p = tip;
      p.position.z() += 8.0 * std::min(tick, 300) / 300.0;
      grasp.step(p);
    }
    LatticeSnapshot snapshot;
    grasp.snapshot(snapshot);
    surface.update(snapshot);
    return attached;
  };
  const Eigen::Vector3d second(18.0, 12.0, top + 1.0);
  SurfaceModel twice(cube);
  ASSERT_GT(pull(twice, Eigen::Vector3d(0.0, 0.0, top + 1.0)).subdividedTriangles, 50);
  const SurfaceAttach again = pull(twice, second);
  SurfaceModel once(cube);
  const SurfaceAttach alone = pull(once, second);
  EXPECT_EQ(again.movedVertices, alone.movedVertices);
  EXPECT_EQ(again.subdividedTriangles, alone.subdividedTriangles);
  ASSERT_EQ(twice.mesh().vertexCount(), once.mesh().vertexCount());
  ASSERT_EQ(twice.mesh().triangleCount(), once.mesh().triangleCount());
  EXPECT_TRUE(twice.mesh().triangles() == once.mesh().triangles());
  EXPECT_EQ((twice.positions() - once.positions()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((twice.normals() - once.normals()).cwiseAbs().maxCoeff(), 0.0);
  // And the second pull did move the surface, by most of the 8 mm.
  EXPECT_GT((once.positions() - once.mesh().positions()).cwiseAbs().maxCoeff(), 5.0);
}

TEST(SurfaceModel, RigidMotionOfAllNodesMovesTheSurfaceRigidly) {
  // With no node held fixed, turning and shifting every node (and the finger with them)
  // turns and shifts the surface, to rounding.
  PullScene scene(10.0, 4);
  Lattice free = scene.grasp.lattice();
  std::fill(free.fixed.begin(), free.fixed.end(), 0);
  SurfaceModel surface(scene.mesh);
  surface.attach(free, scene.start.build.marked, Interpolant::Coons);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -1, 0.5).normalized()));
  const Eigen::Vector3d shift(-7, 3, 11);
  LatticeSnapshot moved;
  moved.positions = free.restPositions;
  for (int n = 0; n < free.nodeCount(); ++n)
    moved.positions.col(n) = q * free.restPositions.col(n) + shift;
  moved.fingerRotation = q;
  surface.update(moved);
  ASSERT_GT(surface.movedVertices().size(), 50u);
  std::vector<std::uint8_t> embedded(surface.mesh().vertexCount(), 0);
  for (const int v : surface.movedVertices()) embedded[v] = 1;
  int inner = 0;
  for (const int v : surface.movedVertices()) {
    const Eigen::Vector3d expected = q * surface.mesh().vertex(v) + shift;
    EXPECT_LT((surface.positions().col(v) - expected).norm(), 1e-9);
    // Normals turn with it where the vertex's whole one-ring moved.
    bool ringMoved = true;
    for (const int t : surface.mesh().trianglesOfVertex(v)) {
      for (int c = 0; c < 3; ++c)
        ringMoved = ringMoved && embedded[surface.mesh().triangles()(c, t)];
    }
    if (!ringMoved) continue;
    ++inner;
    const Eigen::Vector3d restNormal = scene.surface.normals().col(v);
    EXPECT_LT((surface.normals().col(v) - q * restNormal).norm(), 1e-9);
  }
  EXPECT_GT(inner, 20);
}

TEST(SurfaceModel, ShapeHardlyDependsOnTheCellSize) {
  // The paper's Fig. 12 claim: the same 20 mm pull on the sphere with 25 mm and with 8.3 mm
  // cells (both regions 100 mm across, the paper's large pinch r0 = 30 mm) gives nearly the
  // same surface.
  PullScene coarse(25.0, 4, 48, Interpolant::Coons, true, makeSphere(45.0, 48), 30.0);
  PullScene fine(100.0 / 12.0, 12, 48, Interpolant::Coons, true, makeSphere(45.0, 48), 30.0);
  coarse.pull(20.0);
  fine.pull(20.0);
  ASSERT_EQ(coarse.surface.mesh().vertexCount(), fine.surface.mesh().vertexCount());
  const Eigen::Matrix3Xd difference = coarse.surface.positions() - fine.surface.positions();
  const Eigen::VectorXd distance = difference.colwise().norm();
  double rms = 0.0;
  int count = 0;
  for (Eigen::Index v = 0; v < distance.size(); ++v) {
    if ((coarse.surface.positions().col(v) - coarse.surface.mesh().vertex(v)).norm() < 1e-9 &&
        (fine.surface.positions().col(v) - fine.surface.mesh().vertex(v)).norm() < 1e-9) {
      continue;  // neither moved
    }
    rms += distance[v] * distance[v];
    ++count;
  }
  rms = std::sqrt(rms / count);
  RecordProperty("rms_mm", std::to_string(rms));
  RecordProperty("max_mm", std::to_string(distance.maxCoeff()));
  std::printf(
      "25 mm vs 8.3 mm cells, 20 mm pull: RMS %.3f mm, max %.3f mm over %d moved vertices\n", rms,
      distance.maxCoeff(), count);
  // "Hardly depends": well under the pull itself.
  EXPECT_LT(rms, 0.15 * 20.0);
  EXPECT_LT(distance.maxCoeff(), 0.5 * 20.0);
}

TEST(SurfaceModel, ParallelUpdateMatchesTheSerialOne) {
  // Enough vertices (over 20000) that the update does go to the pool.
  PullScene a(10.0, 6, 160), b(10.0, 6, 160);
  ASSERT_GT(a.surface.movedVertices().size(), 20000u);
  // Only b's pool update moves b's surface from rest: a range the pool skipped would keep
  // its rest positions and normals there.
  a.drive(12.0);
  b.drive(12.0);
  ParallelFor pool(2);
  b.surface.update(b.snapshot, &pool);
  a.surface.update(a.snapshot);
  EXPECT_GT((a.surface.positions() - a.surface.mesh().positions()).cwiseAbs().maxCoeff(), 10.0);
  EXPECT_EQ((a.surface.positions() - b.surface.positions()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((a.surface.normals() - b.surface.normals()).cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace palpa::core
