#include "palpa/core/calibration.h"

#include <vector>

#include "palpa/core/lattice.h"
#include "palpa/core/lattice_solver.h"

namespace palpa::core {
namespace {

struct Compression {
  double modulus = 0.0;  // [kPa]
  double poisson = 0.0;
};

// Frictionless plates: the bottom face is held in z, the top face pushed down in z, all
// other motion free but for the three pins that stop rigid drift in x and y.
Compression compressBlock(int n, double cellSize, double k, double strain) {
  RegionGrid grid;
  grid.cells = n;
  grid.cellSize = cellSize;
  grid.origin.setZero();
  std::vector<Eigen::Vector3i> cells;
  for (int id = 0; id < grid.cellCount(); ++id) cells.push_back(grid.cellAt(id));
  const Lattice lattice = assembleLattice(grid, cells, k, 1.06e-6);
  SolverSettings settings;
  settings.maxCgIterations = 2000;
  settings.cgTolerance = 1e-10;
  LatticeSolver solver(lattice, settings);
  const double height = n * cellSize;
  const double d = strain * height;
  std::vector<int> top;
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    const Eigen::Vector3i g = lattice.nodeGrid[node];
    if (g.z() == 0) solver.constrainAxis(node, 2, 0.0);
    if (g.z() == n) {
      solver.constrainAxis(node, 2, height - d);
      top.push_back(node);
    }
  }
  // Pins: corner (0,0,0) in x and y, corner (n,0,0) in y.
  solver.constrainAxis(lattice.nodeAt({0, 0, 0}), 0, 0.0);
  solver.constrainAxis(lattice.nodeAt({0, 0, 0}), 1, 0.0);
  solver.constrainAxis(lattice.nodeAt({n, 0, 0}), 1, 0.0);
  solver.solveStatic(50, 1e-9 * k * cellSize);
  double force = 0.0;
  for (const int node : top) force += solver.springForceOn(node).z();  // springs push up
  const double area = height * height;
  Compression result;
  result.modulus = force * height / (area * d);
  const Eigen::Vector3d widthNow = solver.positions().col(lattice.nodeAt({n, 0, 0})) -
                                   solver.positions().col(lattice.nodeAt({0, 0, 0}));
  result.poisson = (widthNow.x() - height) / height / strain;
  return result;
}

const Compression& unitCell() {
  // Linear regime: a tiny strain, so the factor is the small-strain modulus.
  static const Compression cell = compressBlock(1, 1.0, 1.0, 1e-7);
  return cell;
}

}  // namespace

double latticeModulusFactor() {
  return unitCell().modulus;
}

double latticePoissonRatio() {
  return unitCell().poisson;
}

double springConstantFor(double youngsModulus, double cellSize, Calibration calibration) {
  const double factor =
      calibration == Calibration::Lattice ? latticeModulusFactor() : kPaperModulusFactor;
  return youngsModulus * cellSize / factor;
}

double effectiveModulus(double springConstant, double cellSize) {
  return latticeModulusFactor() * springConstant / cellSize;
}

double measureBlockModulus(int cells, double cellSize, double springConstant, double strain) {
  return compressBlock(cells, cellSize, springConstant, strain).modulus;
}

}  // namespace palpa::core
