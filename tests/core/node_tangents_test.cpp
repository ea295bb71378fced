#include "palpa/core/node_tangents.h"

#include <gtest/gtest.h>

#include <vector>

namespace palpa::core {
namespace {

TEST(NodeTangents, DoNotSpanAnEmptyCell) {
  // Two kept cells of 10 mm in a row with an empty one between them: grid nodes x = 1 and
  // x = 2 are one step apart but share no spring. The second cell is moved rigidly by
  // (5, 3, 0) mm, so every node's tangents must be its own cell's edges, 10 mm along each
  // axis; a tangent across the gap would be (12.5, 1.5, 0) mm along x.
  RegionGrid grid;
  grid.cells = 3;
  grid.cellSize = 10.0;
  const std::vector<Eigen::Vector3i> cells = {{0, 0, 0}, {2, 0, 0}};
  const Lattice lattice = assembleLattice(grid, cells, 1.0, 1.06e-6);
  ASSERT_EQ(lattice.nodeCount(), 16);
  Eigen::Matrix3Xd x = lattice.restPositions;
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    if (lattice.nodeGrid[node].x() >= 2) x.col(node) += Eigen::Vector3d(5.0, 3.0, 0.0);
  }
  NodeTangents tangents(lattice);
  tangents.update(x, Eigen::Quaterniond::Identity());
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d edge = 10.0 * Eigen::Vector3d::Unit(axis);
      EXPECT_LT((tangents.along(axis).col(node) - edge).norm(), 1e-12)
          << "node " << lattice.nodeGrid[node].transpose() << " axis " << axis << ": "
          << tangents.along(axis).col(node).transpose();
    }
  }
}

}  // namespace
}  // namespace palpa::core
