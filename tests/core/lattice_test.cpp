#include "palpa/core/lattice.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numeric>

#include "lattice_fixtures.h"
#include "palpa/core/grasp.h"
#include "palpa/core/procedural_shapes.h"

namespace palpa::core {
namespace {

Lattice blockOf(int n, double k = 2.0) {
  RegionGrid grid;
  grid.cells = n;
  grid.cellSize = 10.0;
  std::vector<Eigen::Vector3i> cells;
  for (int id = 0; id < grid.cellCount(); ++id) cells.push_back(grid.cellAt(id));
  return assembleLattice(grid, cells, k, 1.06e-6);
}

TEST(SpringLattice, SingleCellHas28SpringsOfThreeLengths) {
  const Lattice lattice = blockOf(1);
  EXPECT_EQ(lattice.nodeCount(), 8);
  ASSERT_EQ(lattice.springs.size(), 28u);
  std::map<long, int> byLength;  // rest length in 1e-6 mm -> count
  for (const Spring& s : lattice.springs) {
    EXPECT_EQ(s.multiplicity, 1);
    ++byLength[std::lround(s.restLength * 1e6)];
    // The rest length is the distance between the two rest positions.
    EXPECT_NEAR(s.restLength,
                (lattice.restPositions.col(s.i) - lattice.restPositions.col(s.j)).norm(), 1e-12);
  }
  EXPECT_EQ(byLength[std::lround(10.0 * 1e6)], 12);
  EXPECT_EQ(byLength[std::lround(std::sqrt(2.0) * 10.0 * 1e6)], 12);
  EXPECT_EQ(byLength[std::lround(std::sqrt(3.0) * 10.0 * 1e6)], 4);
}

TEST(SpringLattice, SharedEdgesAndFacesAreDuplicated) {
  // 2 x 2 x 2 cells: 54 distinct edges, 72 face diagonals, 32 body diagonals. The centre
  // line's edges are laid by 4 cells, interior face diagonals by 2 (paper sec. 2.2).
  const double k = 2.0;
  const Lattice lattice = blockOf(2, k);
  EXPECT_EQ(lattice.nodeCount(), 27);
  EXPECT_EQ(lattice.springs.size(), 54u + 72u + 32u);
  int laid = 0;
  for (const Spring& s : lattice.springs) {
    laid += s.multiplicity;
    EXPECT_DOUBLE_EQ(s.stiffness, k * s.multiplicity);
  }
  EXPECT_EQ(laid, 28 * 8);
  EXPECT_EQ(lattice.laidSpringCount(), 28 * 8);
  const int centreBottom = lattice.nodeAt({1, 1, 0});
  const int centre = lattice.nodeAt({1, 1, 1});
  const int cornerBottom = lattice.nodeAt({0, 0, 0});
  const int cornerUp = lattice.nodeAt({0, 0, 1});
  const int faceCentre = lattice.nodeAt({1, 0, 1});  // interior face x-z between two cells
  auto multiplicityOf = [&](int a, int b) {
    for (const Spring& s : lattice.springs) {
      if ((s.i == a && s.j == b) || (s.i == b && s.j == a)) return s.multiplicity;
    }
    return -1;
  };
  EXPECT_EQ(multiplicityOf(centreBottom, centre), 4);
  EXPECT_EQ(multiplicityOf(cornerBottom, cornerUp), 1);
  // Face diagonals on the interior plane z = L: shared by the cells above and below.
  EXPECT_EQ(multiplicityOf(cornerUp, centre), 2);
  EXPECT_EQ(multiplicityOf(faceCentre, lattice.nodeAt({0, 1, 1})), 2);
  EXPECT_EQ(multiplicityOf(cornerBottom, centre), 1);  // body diagonal
}

TEST(SpringLattice, LumpedMassesAddUpToTheBlock) {
  const Lattice lattice = blockOf(3);
  const double total = std::accumulate(lattice.nodeMass.begin(), lattice.nodeMass.end(), 0.0);
  EXPECT_NEAR(total, 1.06e-6 * 27 * 1000.0, 1e-15);
  EXPECT_NEAR(lattice.nodeMass[lattice.nodeAt({0, 0, 0})], 1.06e-6 * 1000.0 / 8.0, 1e-18);
  EXPECT_NEAR(lattice.nodeMass[lattice.nodeAt({1, 1, 1})], 1.06e-6 * 1000.0, 1e-18);
}

TEST(SpringLattice, GraspFixesOnlyBoundaryNodesInsideTheObject) {
  const TriangleMesh sphere = makeSphere(45.0, 24);
  const MeshBvh bvh(sphere);
  GraspSettings settings;
  Grasp grasp(bvh, settings);
  Pose tip;
  tip.position = Eigen::Vector3d(0, 0, 46);
  ASSERT_EQ(grasp.begin(tip).status, GraspStatus::Started);
  const Lattice& lattice = grasp.lattice();
  ASSERT_GT(lattice.fixedCount(), 0);
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    if (!lattice.fixed[node]) continue;
    EXPECT_TRUE(lattice.grid.onBoundary(lattice.nodeGrid[node]));
    EXPECT_LT(lattice.restPositions.col(node).norm(), 45.0);
  }
  EXPECT_FALSE(lattice.fixed[lattice.operationNode]);
  EXPECT_NEAR((lattice.restPositions.col(lattice.operationNode) - Eigen::Vector3d(0, 0, 45)).norm(),
              0.0, 1e-9);
}

}  // namespace
}  // namespace palpa::core
