#pragma once

#include <vector>

#include "palpa/core/calibration.h"
#include "palpa/core/lattice.h"

namespace palpa::test {

// A full block of n^3 cells of edge L with its corner at the origin, the bottom face (z = 0)
// fixed and the operation node at the centre of the top face: the paper's cube model, as
// used by the benchmarks and the solver tests.
inline core::Lattice makeBlock(int n, double cellSize, double youngsModulus_kPa,
                               core::Calibration calibration = core::Calibration::Lattice) {
  core::RegionGrid grid;
  grid.cells = n;
  grid.cellSize = cellSize;
  grid.origin.setZero();
  grid.operationNode = Eigen::Vector3i(n / 2, n / 2, n);
  std::vector<Eigen::Vector3i> cells;
  for (int id = 0; id < grid.cellCount(); ++id) cells.push_back(grid.cellAt(id));
  core::Lattice lattice = core::assembleLattice(
      grid, cells, core::springConstantFor(youngsModulus_kPa, cellSize, calibration), 1.06e-6);
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    lattice.fixed[node] = lattice.nodeGrid[node].z() == 0;
  }
  lattice.operationNode = lattice.nodeAt(grid.operationNode);
  return lattice;
}

}  // namespace palpa::test
