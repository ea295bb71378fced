#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "palpa/core/region_grid.h"
#include "palpa/core/spring_kernel.h"

namespace palpa::core {

// One spring between two lattice nodes. Each cell lays its 28 corner pairs with the same
// constant k (paper sec. 2.2); where cells share an edge or a face the laid springs are
// duplicated, and here the copies of one node pair are summed into one spring of stiffness
// k * multiplicity, which has the same force and energy.
struct Spring {
  int i = 0;
  int j = 0;
  double stiffness = 0.0;   // [mN/mm], k * multiplicity
  double restLength = 0.0;  // [mm]
  int multiplicity = 0;     // laid copies: edges up to 4, face diagonals up to 2, body 1
};

// A node whose position follows others: a corner of a fine cell on an edge or face of a coarser
// neighbour, x = sum w_m x_m over 2 (edge) or 4 (face) masters, so that the graded lattice
// stays conforming (the fine face is the coarse face's bilinear patch).
struct HangingNode {
  int node = -1;
  int count = 0;
  std::array<int, 4> masters{};
  std::array<double, 4> weights{};
};

// One level of a graded lattice: cells of edge L0 2^level in a box of `grid`, whose inner part
// is refined into the level below. `cellOfGrid` maps the box's grid cells to lattice cells.
struct LatticeLevel {
  RegionGrid grid;
  std::vector<int> cellOfGrid;  // grid.cellCount() lattice cell ids, -1 where none
};

// The coarse mechanical model: plain data, built at grasp start, read by the solver.
// Level 0 is the paper's region (`grid`, nodes addressed by `nodeGrid`); a graded lattice adds
// coarser levels around it, out to the whole organ. Cells of level l have edge L 2^l.
struct Lattice {
  RegionGrid grid;                            // level 0
  Eigen::Matrix3Xd restPositions;             // 3 x #nodes [mm]
  std::vector<Eigen::Vector3i> nodeGrid;      // #nodes grid coordinates
  std::vector<int> nodeOfGridNode;            // (n+1)^3 grid node id -> node, -1 if absent
  std::vector<Eigen::Vector3i> cellGrid;      // #cells grid coordinates
  std::vector<std::array<int, 8>> cellNodes;  // #cells corners, corner c at offset bits (x,y,z)
  std::vector<Spring> springs;                // unique node pairs
  std::vector<double> nodeMass;               // #nodes [kg], rho L^3 / 8 per incident cell
  std::vector<std::uint8_t> fixed;            // #nodes, 1 where the node is held at rest
  int operationNode = -1;                     // the node that follows the finger
  double springConstant = 0.0;                // k of one laid spring of level 0 [mN/mm]
  // The volume term of each cell, (lambda' / 2) (dV / V0)^2 V0, that lets Poisson's ratio
  // rise above the springs' 1/4 [kPa]; 0: springs only (the paper).
  double volumeModulus_kPa = 0.0;
  SpringLaw springLaw = SpringLaw::Hooke;
  std::vector<std::uint8_t> cellLevel;  // #cells level, 0 = the region's cells
  std::vector<double> cellWeight;       // #cells stiffness weight: 1, or the inside fraction
  std::vector<LatticeLevel> levels;     // levels[0].grid == grid
  std::vector<HangingNode> hanging;     // nodes that follow coarser neighbours

  int nodeCount() const { return static_cast<int>(restPositions.cols()); }
  int cellCount() const { return static_cast<int>(cellGrid.size()); }
  int laidSpringCount() const { return 28 * cellCount(); }
  int fixedCount() const;
  // The node at grid coordinate g, or -1.
  int nodeAt(const Eigen::Vector3i& g) const;
  double cellSize(int cell) const { return grid.cellSize * (1 << cellLevel[cell]); }
  // The finest cell holding point p and p's parameters in it, (p - P_000) / L_cell in
  // [0, 1]^3; -1 if no cell holds it.
  int locate(const Eigen::Vector3d& p, Eigen::Vector3d& rst) const;
};

// The trilinear weight of a cell's corner c (offset bits (x, y, z), as Lattice::cellNodes) at
// parameters rst in [0, 1]^3.
inline double trilinearWeight(int c, const Eigen::Vector3d& rst) noexcept {
  return ((c & 1) ? rst.x() : 1.0 - rst.x()) * ((c & 2) ? rst.y() : 1.0 - rst.y()) *
         ((c & 4) ? rst.z() : 1.0 - rst.z());
}

// Lays the 28 springs of each listed cell and the lumped masses: the 12 edges and 12 face
// diagonals at k, the 4 body diagonals at bodyWeight x k. No node is fixed and there is no
// operation node yet: the caller sets the boundary conditions.
Lattice assembleLattice(const RegionGrid& grid, std::span<const Eigen::Vector3i> cells,
                        double springConstant_mNpmm, double density_kgpmm3,
                        double bodyWeight = 1.0);

// A graded lattice: level l lays its cells (grid coordinates of levels[l].grid) with springs of
// k 2^l scaled by each cell's weight; corners shared across levels are one node, and corners of
// finer cells on a coarser cell's edge or face hang on its corners. levels[0].grid becomes
// `grid` and its nodes come first, in grid order.
Lattice assembleGradedLattice(std::span<const RegionGrid> grids,
                              std::span<const std::vector<Eigen::Vector3i>> cells,
                              std::span<const std::vector<double>> weights,
                              double springConstant_mNpmm, double density_kgpmm3,
                              double bodyWeight = 1.0);

}  // namespace palpa::core
