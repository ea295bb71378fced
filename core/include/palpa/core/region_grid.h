#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace palpa::core {

// The cube region of n x n x n cells of edge L, axis aligned, placed so that the operation
// point is a grid node (method step 1). Cells and nodes are addressed by integer grid
// coordinates; ids run x fastest.
struct RegionGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();              // corner of cell (0,0,0) [mm]
  double cellSize = 10.0;                                        // L [mm]
  int cells = 4;                                                 // n
  Eigen::Vector3i operationNode = Eigen::Vector3i::Constant(2);  // grid node of the op point

  int nodesPerSide() const { return cells + 1; }
  int cellCount() const { return cells * cells * cells; }
  int nodeCount() const { return nodesPerSide() * nodesPerSide() * nodesPerSide(); }
  int cellId(const Eigen::Vector3i& c) const { return c.x() + cells * (c.y() + cells * c.z()); }
  int nodeId(const Eigen::Vector3i& g) const {
    return g.x() + nodesPerSide() * (g.y() + nodesPerSide() * g.z());
  }
  Eigen::Vector3i cellAt(int id) const {
    return {id % cells, (id / cells) % cells, id / (cells * cells)};
  }
  Eigen::Vector3d nodePosition(const Eigen::Vector3i& g) const {
    return origin + cellSize * g.cast<double>();
  }
  Eigen::AlignedBox3d cellBox(const Eigen::Vector3i& c) const {
    return {nodePosition(c), nodePosition(c + Eigen::Vector3i::Ones())};
  }
  Eigen::AlignedBox3d box() const {
    return {origin, origin + Eigen::Vector3d::Constant(cellSize * cells)};
  }
  bool onBoundary(const Eigen::Vector3i& g) const {
    return g.minCoeff() == 0 || g.maxCoeff() == cells;
  }
};

// Centred on the operation point: for even n exactly, for odd n the op node is the one just
// below the centre on each axis.
inline RegionGrid makeRegionGrid(const Eigen::Vector3d& operationPoint, double cellSize,
                                 int cells) {
  RegionGrid grid;
  grid.cellSize = cellSize;
  grid.cells = cells;
  grid.operationNode = Eigen::Vector3i::Constant(cells / 2);
  grid.origin = operationPoint - cellSize * grid.operationNode.cast<double>();
  return grid;
}

}  // namespace palpa::core
