#pragma once

#include <vector>

#include "palpa/core/lattice.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/core/region_select.h"

namespace palpa::core {

struct LatticeParams {
  double cellSize_mm = 10.0;
  int cells = 4;  // n of the n^3 region
  SelectionMode selection = SelectionMode::Walk;
  double springConstant_mNpmm = 1.0;  // k of one laid spring
  double density_kgpmm3 = 1.06e-6;    // tissue, references.md
};

enum class BuildStatus {
  Ok,
  NoSurface,    // the seed triangle does not reach the region
  NoCells,      // no cell holds marked surface
  WholeObject,  // the region holds the whole object: its far side was anchored instead
};

struct BuildReport {
  BuildStatus status = BuildStatus::Ok;
  int markedTriangles = 0;
  int surfaceCells = 0;
  int interiorCells = 0;
  int windingQueries = 0;
  std::vector<int> marked;  // sorted marked triangle ids
};

// Method steps 1-4 and the boundary conditions of sec. 2.2: walk (or select) the surface
// around the operation point, keep its cells and the interior cells beneath, lay the
// springs, fix the nodes on region faces that cut the object (those inside it), and make the
// node at the operation point the operation node.
BuildReport buildLattice(const MeshBvh& bvh, const Eigen::Vector3d& operationPoint,
                         int seedTriangle, const LatticeParams& params, Lattice& out);

}  // namespace palpa::core
