#include "palpa/core/region_select.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "palpa/core/geometry_kernels.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/core/region_grid.h"

namespace palpa::core {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;

// Two meshes as one: the second's vertex indices shifted past the first's, and its
// positions moved by `offset`.
TriangleMesh merged(const TriangleMesh& a, const TriangleMesh& b, const Vector3d& offset) {
  Eigen::Matrix3Xd p(3, a.vertexCount() + b.vertexCount());
  p << a.positions(), b.positions().colwise() + offset;
  Eigen::Matrix3Xi t(3, a.triangleCount() + b.triangleCount());
  t << a.triangles(), (b.triangles().array() + a.vertexCount()).matrix();
  return TriangleMesh(p, t);
}

// The cube without the triangles of its face z = -50.
TriangleMesh cubeWithoutBottom(int resolution) {
  const TriangleMesh cube = makeCube(100.0, resolution);
  std::vector<int> kept;
  for (int t = 0; t < cube.triangleCount(); ++t) {
    const double z = (cube.corner(t, 0) + cube.corner(t, 1) + cube.corner(t, 2)).z() / 3.0;
    if (z > -50.0 + 1e-9) kept.push_back(t);
  }
  Eigen::Matrix3Xi triangles(3, kept.size());
  for (size_t k = 0; k < kept.size(); ++k) triangles.col(k) = cube.triangles().col(kept[k]);
  return TriangleMesh(cube.positions(), triangles);
}

// Does any of `triangles` pass through the inside of `box` (more than touching it)? A brute
// force over the triangles with the box shrunk by 1 um.
bool strictlyContainsAny(const TriangleMesh& mesh, const std::vector<int>& triangles,
                         const Eigen::AlignedBox3d& box) {
  const Vector3d half = 0.5 * box.sizes() - Vector3d::Constant(1e-6);
  return std::any_of(triangles.begin(), triangles.end(), [&](int t) {
    return triangleBoxOverlap(box.center(), half, mesh.corner(t, 0), mesh.corner(t, 1),
                              mesh.corner(t, 2));
  });
}

std::vector<int> range(int begin, int end) {
  std::vector<int> out;
  for (int t = begin; t < end; ++t) out.push_back(t);
  return out;
}

int count(const CellSelection& s, CellKind kind) {
  return static_cast<int>(std::count(s.kind.begin(), s.kind.end(), kind));
}

// Paper Fig. 10: two spheres of radius 45 with a 12 mm gap, A at the origin and B at
// x = 102. The region around A's point (45,0,0) spans x in [25, 65], so it also holds part
// of B, whose surface starts at x = 57.
class RegionSelectTwoSpheres : public ::testing::Test {
 protected:
  RegionSelectTwoSpheres()
      : sphere_(makeSphere(45.0, 16)),
        mesh_(merged(sphere_, sphere_, Vector3d(102, 0, 0))),
        bvh_(mesh_),
        grid_(makeRegionGrid(Vector3d(45, 0, 0), 10.0, 4)),
        seed_(bvh_.closestPoint(Vector3d(45, 0, 0)).triangle) {}

  bool onA(int t) const { return t < sphere_.triangleCount(); }

  TriangleMesh sphere_;
  TriangleMesh mesh_;
  MeshBvh bvh_;
  RegionGrid grid_;
  int seed_;
};

TEST_F(RegionSelectTwoSpheres, WalkMarksOnlyTheSeedObject) {
  ASSERT_TRUE(onA(seed_));
  const std::vector<int> walk = walkRegion(mesh_, grid_, seed_);
  ASSERT_FALSE(walk.empty());
  EXPECT_TRUE(std::is_sorted(walk.begin(), walk.end()));
  EXPECT_EQ(std::adjacent_find(walk.begin(), walk.end()), walk.end());  // no duplicates
  for (const int t : walk) EXPECT_TRUE(onA(t)) << "triangle " << t << " is on sphere B";
  EXPECT_TRUE(std::binary_search(walk.begin(), walk.end(), seed_));
}

TEST_F(RegionSelectTwoSpheres, DistanceSelectionTakesBothObjects) {
  const std::vector<int> near = selectByDistance(bvh_, grid_);
  EXPECT_TRUE(std::is_sorted(near.begin(), near.end()));
  const auto firstOfB = std::find_if(near.begin(), near.end(), [&](int t) { return !onA(t); });
  EXPECT_NE(firstOfB, near.begin());
  EXPECT_NE(firstOfB, near.end()) << "the region overlaps sphere B, it must be selected";
}

TEST_F(RegionSelectTwoSpheres, WalkIsTheConnectedPartOfTheDistanceSelection) {
  // A's surface inside the region is one patch (a graph over |y|, |z| <= 20), so the walk
  // reaches all of it: it equals the distance selection restricted to A.
  const std::vector<int> walk = walkRegion(mesh_, grid_, seed_);
  std::vector<int> nearA;
  for (const int t : selectByDistance(bvh_, grid_)) {
    if (onA(t)) nearA.push_back(t);
  }
  EXPECT_EQ(walk, nearA);
}

TEST_F(RegionSelectTwoSpheres, DistanceSelectionMatchesBruteForce) {
  std::vector<int> expected;
  const Eigen::AlignedBox3d region = grid_.box();
  for (int t = 0; t < mesh_.triangleCount(); ++t) {
    if (triangleBoxOverlap(region.center(), 0.5 * region.sizes(), mesh_.corner(t, 0),
                           mesh_.corner(t, 1), mesh_.corner(t, 2))) {
      expected.push_back(t);
    }
  }
  EXPECT_EQ(selectByDistance(bvh_, grid_), expected);
}

TEST_F(RegionSelectTwoSpheres, CellsOfTheOtherObjectAreForeign) {
  const std::vector<int> walk = walkRegion(mesh_, grid_, seed_);
  const CellSelection cells = selectCells(bvh_, grid_, walk);
  ASSERT_EQ(cells.kind.size(), 64u);
  const std::vector<int> trianglesOfB = range(sphere_.triangleCount(), mesh_.triangleCount());
  int foreign = 0;
  for (int id = 0; id < grid_.cellCount(); ++id) {
    const Eigen::AlignedBox3d box = grid_.cellBox(grid_.cellAt(id));
    const bool hasMarked = strictlyContainsAny(mesh_, walk, box);
    const bool hasB = strictlyContainsAny(mesh_, trianglesOfB, box);
    const Vector3d centre = box.center();
    if (hasMarked) {
      EXPECT_EQ(cells.kind[id], CellKind::Surface) << "cell " << id;
    } else if (hasB) {
      EXPECT_EQ(cells.kind[id], CellKind::Foreign) << "cell " << id;
      ++foreign;
    }
    // Nothing of B (its surface or its inside) is in the model.
    if ((centre - Vector3d(102, 0, 0)).norm() < 45.0 || hasB) {
      EXPECT_NE(cells.kind[id], CellKind::Surface) << "cell " << id;
      EXPECT_NE(cells.kind[id], CellKind::Interior) << "cell " << id;
    }
    if (cells.kind[id] == CellKind::Interior) {
      EXPECT_LT(centre.norm(), 45.0) << "cell " << id << " is not inside sphere A";
    }
  }
  EXPECT_GT(foreign, 0);
  EXPECT_EQ(count(cells, CellKind::Foreign), foreign);
  EXPECT_EQ(cells.surfaceCells, count(cells, CellKind::Surface));
  EXPECT_EQ(cells.interiorCells, count(cells, CellKind::Interior));
  EXPECT_GT(cells.surfaceCells, 0);
  EXPECT_GT(cells.interiorCells, 0);
}

TEST_F(RegionSelectTwoSpheres, DistanceSelectionPutsTheOtherObjectIntoTheModel) {
  // The comparison of Fig. 10: selecting by distance, B's cells become surface cells.
  const CellSelection cells = selectCells(bvh_, grid_, selectByDistance(bvh_, grid_));
  EXPECT_EQ(count(cells, CellKind::Foreign), 0);
  const std::vector<int> trianglesOfB = range(sphere_.triangleCount(), mesh_.triangleCount());
  int cellsOfB = 0;
  for (int id = 0; id < grid_.cellCount(); ++id) {
    if (strictlyContainsAny(mesh_, trianglesOfB, grid_.cellBox(grid_.cellAt(id)))) {
      EXPECT_EQ(cells.kind[id], CellKind::Surface) << "cell " << id;
      ++cellsOfB;
    }
  }
  EXPECT_GT(cellsOfB, 0);
}

TEST(RegionSelect, WalkFromBadOrDistantSeedIsEmpty) {
  const TriangleMesh sphere = makeSphere(45.0, 8);
  const RegionGrid grid = makeRegionGrid(Vector3d(0, 0, 45), 10.0, 4);
  EXPECT_TRUE(walkRegion(sphere, grid, -1).empty());
  EXPECT_TRUE(walkRegion(sphere, grid, sphere.triangleCount()).empty());
  // A triangle on the far side (z < -40) is outside the region, so nothing is reached.
  const MeshBvh bvh(sphere);
  const int far = bvh.closestPoint(Vector3d(0, 0, -45)).triangle;
  EXPECT_TRUE(walkRegion(sphere, grid, far).empty());
}

// The cube of edge 100 seen from the middle of its top face: the region of 4^3 cells of
// 10 mm around (0,0,50) spans z in [30, 70], and the face z = 50 lies on a grid plane.
// The layer below the face is surface, the one below that interior, the two above air.
TEST(RegionSelect, CubeTopFaceOnGridPlane) {
  const RegionGrid grid = makeRegionGrid(Vector3d(0, 0, 50), 10.0, 4);
  ASSERT_EQ(grid.origin, Vector3d(-20, -20, 30));
  // The answer must not depend on how the face is triangulated; at n = 10 the triangle
  // edges lie on grid planes too.
  for (const int n : {1, 4, 7, 10}) {
    SCOPED_TRACE("cube resolution " + std::to_string(n));
    const TriangleMesh cube = makeCube(100.0, n);
    const MeshBvh bvh(cube);
    const int seed = bvh.closestPoint(Vector3d(0, 0, 50)).triangle;
    const std::vector<int> walk = walkRegion(cube, grid, seed);
    const CellSelection cells = selectCells(bvh, grid, walk);
    int perLayer[4][4] = {};  // [z layer][kind]
    for (int id = 0; id < grid.cellCount(); ++id) {
      ++perLayer[grid.cellAt(id).z()][static_cast<int>(cells.kind[id])];
    }
    const int interior = static_cast<int>(CellKind::Interior);
    const int surface = static_cast<int>(CellKind::Surface);
    const int empty = static_cast<int>(CellKind::Empty);
    EXPECT_EQ(perLayer[0][interior], 16) << "z in [30, 40]";
    EXPECT_EQ(perLayer[1][surface], 16) << "z in [40, 50]";
    EXPECT_EQ(perLayer[2][empty], 16) << "z in [50, 60]";
    EXPECT_EQ(perLayer[3][empty], 16) << "z in [60, 70]";
    EXPECT_EQ(cells.surfaceCells, 16);
    EXPECT_EQ(cells.interiorCells, 16);
    EXPECT_EQ(count(cells, CellKind::Foreign), 0);
  }
}

TEST(RegionSelect, CubeTopFaceInsideCellLayer) {
  // Around (0,0,47) the layers are [27,37], [37,47], [47,57], [57,67]: the face z = 50
  // crosses the third, the two below are inside, the top one is air.
  const RegionGrid grid = makeRegionGrid(Vector3d(0, 0, 47), 10.0, 4);
  const TriangleMesh cube = makeCube(100.0, 6);
  const MeshBvh bvh(cube);
  const std::vector<int> walk =
      walkRegion(cube, grid, bvh.closestPoint(Vector3d(0, 0, 50)).triangle);
  const CellSelection cells = selectCells(bvh, grid, walk);
  for (int id = 0; id < grid.cellCount(); ++id) {
    const int z = grid.cellAt(id).z();
    const CellKind expected = z < 2    ? CellKind::Interior
                              : z == 2 ? CellKind::Surface
                                       : CellKind::Empty;
    EXPECT_EQ(cells.kind[id], expected) << "cell " << id;
  }
  EXPECT_EQ(cells.surfaceCells, 16);
  EXPECT_EQ(cells.interiorCells, 32);
}

TEST(RegionSelect, CubeInteriorGrowsThroughDeepRegion) {
  // 8^3 cells of 10 mm around (0,0,50): z in [10, 90]. Below the face layer the interior
  // must be grown three layers deep; the four layers above the face are air.
  const RegionGrid grid = makeRegionGrid(Vector3d(0, 0, 50), 10.0, 8);
  const TriangleMesh cube = makeCube(100.0, 5);
  const MeshBvh bvh(cube);
  const std::vector<int> walk =
      walkRegion(cube, grid, bvh.closestPoint(Vector3d(0, 0, 50)).triangle);
  const CellSelection cells = selectCells(bvh, grid, walk);
  for (int id = 0; id < grid.cellCount(); ++id) {
    const int z = grid.cellAt(id).z();
    const CellKind expected = z < 3    ? CellKind::Interior
                              : z == 3 ? CellKind::Surface
                                       : CellKind::Empty;
    EXPECT_EQ(cells.kind[id], expected) << "cell " << id;
  }
  EXPECT_EQ(cells.surfaceCells, 64);
  EXPECT_EQ(cells.interiorCells, 192);
}

TEST(RegionSelect, CubeCornerRegion) {
  // Around the corner (50,50,50) the region is [30, 70]^3 and three faces lie on grid
  // planes. Of the 2 x 2 x 2 cells inside the cube, the 7 that touch a face are surface and
  // only [30, 40]^3 is interior; the other 56 cells are air.
  const RegionGrid grid = makeRegionGrid(Vector3d(50, 50, 50), 10.0, 4);
  const TriangleMesh cube = makeCube(100.0, 10);
  const MeshBvh bvh(cube);
  const std::vector<int> walk =
      walkRegion(cube, grid, bvh.closestPoint(Vector3d(50, 50, 50)).triangle);
  const CellSelection cells = selectCells(bvh, grid, walk);
  for (int id = 0; id < grid.cellCount(); ++id) {
    const Vector3i c = grid.cellAt(id);
    const CellKind expected = c.maxCoeff() > 1        ? CellKind::Empty
                              : c == Vector3i::Zero() ? CellKind::Interior
                                                      : CellKind::Surface;
    EXPECT_EQ(cells.kind[id], expected) << "cell " << c.transpose();
  }
  EXPECT_EQ(cells.surfaceCells, 7);
  EXPECT_EQ(cells.interiorCells, 1);
}

TEST(RegionSelect, WalkCrossesSharedVertices) {
  // The walk continues through vertices, not only edges: two triangles that share only one
  // vertex are one patch. Try the shared vertex as each corner of the seed.
  const RegionGrid grid = makeRegionGrid(Vector3d::Zero(), 10.0, 4);  // [-20, 20]^3
  for (int corner = 0; corner < 3; ++corner) {
    Eigen::Matrix3Xd p(3, 5);
    p.col(0) = Vector3d(0, 0, 0);  // shared
    p.col(1) = Vector3d(-10, -2, 0);
    p.col(2) = Vector3d(-10, 2, 0);
    p.col(3) = Vector3d(10, -2, 1);
    p.col(4) = Vector3d(10, 2, 1);
    Eigen::Vector3i seed(1, 2, 0);
    std::rotate(seed.data(), seed.data() + (corner + 1) % 3, seed.data() + 3);
    Eigen::Matrix3Xi t(3, 2);
    t.col(0) = seed;
    t.col(1) = Eigen::Vector3i(0, 3, 4);
    const TriangleMesh bowtie(p, t);
    EXPECT_EQ(walkRegion(bowtie, grid, 0), std::vector<int>({0, 1})) << "corner " << corner;
  }
}

TEST(RegionSelect, SphereCellsLieInsideOrOnTheSurface) {
  const double r = 45.0;
  const TriangleMesh sphere = makeSphere(r, 24);
  const MeshBvh bvh(sphere);
  // The smallest distance from the centre to any triangle: the polyhedron contains the ball
  // of that radius.
  const double inner = bvh.closestPoint(Vector3d::Zero()).distance;
  ASSERT_GT(inner, 44.0);
  for (const Vector3d& op :
       {Vector3d(0, 0, r), Vector3d(r, 0, 0), Vector3d(Vector3d(r, r, r).normalized() * r)}) {
    SCOPED_TRACE("operation point " + std::to_string(op.x()) + " " + std::to_string(op.y()) + " " +
                 std::to_string(op.z()));
    const RegionGrid grid = makeRegionGrid(op, 10.0, 4);
    const int seed = bvh.closestPoint(op).triangle;
    const std::vector<int> walk = walkRegion(sphere, grid, seed);
    const CellSelection cells = selectCells(bvh, grid, walk);
    int interiorCells = 0;
    for (int id = 0; id < grid.cellCount(); ++id) {
      const Eigen::AlignedBox3d box = grid.cellBox(grid.cellAt(id));
      double farthest = 0.0;
      for (int k = 0; k < 8; ++k) {
        farthest =
            std::max(farthest, box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)).norm());
      }
      const double nearest = box.exteriorDistance(Vector3d::Zero());
      const CellKind kind = cells.kind[id];
      EXPECT_NE(kind, CellKind::Foreign) << "cell " << id;  // one connected cap
      if (kind == CellKind::Interior) {
        ++interiorCells;
        EXPECT_LT(box.center().norm(), r) << "cell " << id;
      }
      if (kind == CellKind::Surface || kind == CellKind::Interior) {
        EXPECT_LE(nearest, r) << "cell " << id << " lies entirely outside the sphere";
      }
      if (kind == CellKind::Surface) {
        EXPECT_GE(farthest, inner) << "cell " << id << " cannot hold surface";
      }
      // A cell wholly inside the polyhedron is interior, one wholly outside the ball empty,
      // and one that the marked surface passes through is surface.
      if (farthest < inner) {
        EXPECT_EQ(kind, CellKind::Interior) << "cell " << id;
      }
      if (nearest > r) {
        EXPECT_EQ(kind, CellKind::Empty) << "cell " << id;
      }
      if (strictlyContainsAny(sphere, walk, box)) {
        EXPECT_EQ(kind, CellKind::Surface) << "cell " << id;
      }
    }
    EXPECT_GT(interiorCells, 0);
    EXPECT_EQ(cells.interiorCells, interiorCells);
  }
}

TEST(RegionSelect, OpenCubeStillFindsItsInside) {
  // Without its bottom face the cube is open, but from the top layers the missing face
  // subtends little: the winding number there stays well above 1/2, so the result is the
  // closed cube's. On an open mesh each cell is asked on its own, so it needs more winding
  // queries than the closed cube does.
  const RegionGrid grid = makeRegionGrid(Vector3d(0, 0, 50), 10.0, 4);
  const TriangleMesh open = cubeWithoutBottom(5);
  ASSERT_FALSE(open.isClosed());
  const MeshBvh openBvh(open);
  const CellSelection openCells = selectCells(
      openBvh, grid, walkRegion(open, grid, openBvh.closestPoint(Vector3d(0, 0, 50)).triangle));
  const TriangleMesh closed = makeCube(100.0, 5);
  const MeshBvh closedBvh(closed);
  const CellSelection closedCells =
      selectCells(closedBvh, grid,
                  walkRegion(closed, grid, closedBvh.closestPoint(Vector3d(0, 0, 50)).triangle));
  EXPECT_EQ(openCells.kind, closedCells.kind);
  EXPECT_EQ(openCells.surfaceCells, 16);
  EXPECT_EQ(openCells.interiorCells, 16);
  EXPECT_GT(openCells.windingQueries, closedCells.windingQueries);
}

TEST(RegionSelect, GridGeometry) {
  // makeRegionGrid puts the operation point on the centre node for even n and on the node
  // just below the centre for odd n.
  const RegionGrid even = makeRegionGrid(Vector3d(1, 2, 3), 5.0, 4);
  EXPECT_EQ(even.operationNode, Vector3i(2, 2, 2));
  EXPECT_EQ(even.nodePosition(even.operationNode), Vector3d(1, 2, 3));
  EXPECT_EQ(even.box().center(), Vector3d(1, 2, 3));
  const RegionGrid odd = makeRegionGrid(Vector3d(1, 2, 3), 5.0, 3);
  EXPECT_EQ(odd.operationNode, Vector3i(1, 1, 1));
  EXPECT_EQ(odd.nodePosition(odd.operationNode), Vector3d(1, 2, 3));
  EXPECT_EQ(odd.box().min(), Vector3d(-4, -3, -2));
  EXPECT_EQ(odd.box().max(), Vector3d(11, 12, 13));
  // Ids run x fastest and round-trip.
  EXPECT_EQ(even.cellId(Vector3i(1, 0, 0)), 1);
  EXPECT_EQ(even.cellId(Vector3i(0, 1, 0)), 4);
  EXPECT_EQ(even.cellId(Vector3i(0, 0, 1)), 16);
  for (int id = 0; id < even.cellCount(); ++id) EXPECT_EQ(even.cellId(even.cellAt(id)), id);
  EXPECT_EQ(even.nodeId(Vector3i(4, 4, 4)), even.nodeCount() - 1);
  EXPECT_TRUE(even.onBoundary(Vector3i(0, 2, 2)));
  EXPECT_TRUE(even.onBoundary(Vector3i(2, 4, 2)));
  EXPECT_FALSE(even.onBoundary(Vector3i(1, 2, 3)));
}

}  // namespace
}  // namespace palpa::core
