#pragma once

#include <vector>

#include "palpa/core/lattice.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/core/region_select.h"

namespace palpa::core {

// What holds the lattice at the edge of the region.
enum class RegionBoundary {
  // The paper: the region's nodes on faces that cut the object are fixed. The force then
  // depends on the region's size (the fixed faces stiffen it).
  Fixed,
  // Coarser levels around the region (cells of 2L, 4L, ...; each box twice the last) out to
  // the whole organ, so that only the organ's own support holds it.
  Graded,
};

// A lattice as the settings give it: its cells, how its surface is chosen, what holds its
// edge, its springs' law and the tissue's density.
struct LatticeSettings {
  double cellSize_mm = 10.0;  // level 0
  int cells = 4;              // n of the n^3 region; Graded rounds it up to a multiple of 4
  SelectionMode selection = SelectionMode::Walk;
  SpringLaw springLaw = SpringLaw::Hooke;
  double density_kgpmm3 = 1.06e-6;  // tissue, references.md
  RegionBoundary boundary = RegionBoundary::Fixed;
  int maxLevels = 8;  // Graded: at most this many levels, level 0 included
  // Graded: no coarser cells than this [mm], 0: cellSize_mm; that level then covers the
  // whole organ, since cells much larger than the organ's thickness make it too stiff in
  // bending.
  double maxCellSize_mm = 0.0;
  // Graded: weight each surface cell's springs, volume term and mass by the fraction of it
  // inside the organ (8 winding-number samples), so that cells sticking out of the organ do
  // not stiffen it (paper sec. 4).
  bool insideWeights = true;
};

// What buildLattice() lays: the settings, with the material the tissue gives the springs.
struct LatticeParams : LatticeSettings {
  double springConstant_mNpmm = 1.0;  // k of one laid spring of level 0
  double volumeModulus_kPa = 0.0;     // lambda' of each cell's volume term
  double bodyWeight = 1.0;            // the body diagonals' k per k (LatticeMaterial)
  // Something else holds the organ (a support bond): do not anchor a whole object.
  bool supported = false;
};

// The level-l grids of a graded lattice around `operationPoint`, from level 0 (n cells of
// edge L, the point a node) outwards, each box twice the last and aligned to its cells,
// until one holds `objectBounds` or there are maxLevels; the last level allowed (by
// maxLevels or maxCellSize) is widened to hold the object, to at most 4 n of its cells each
// way.
std::vector<RegionGrid> gradedGrids(const Eigen::Vector3d& operationPoint, double cellSize_mm,
                                    int cells, int maxLevels,
                                    const Eigen::AlignedBox3d& objectBounds,
                                    double maxCellSize_mm = 1e9);
// An upper bound on the nodes of any lattice these parameters build on an object within
// `bounds`.
int maxLatticeNodes(const LatticeParams& params, const Eigen::AlignedBox3d& bounds);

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
  int levels = 1;
  int hangingNodes = 0;
  std::vector<int> marked;  // sorted marked triangle ids: level 0's, or the outermost level's
};

// Method steps 1-4 and the boundary conditions of sec. 2.2: walk (or select) the surface
// around the operation point, keep its cells and the interior cells beneath, lay the
// springs, fix the nodes on region faces that cut the object (those inside it), and make the
// node at the operation point the operation node.
BuildReport buildLattice(const MeshBvh& bvh, const Eigen::Vector3d& operationPoint,
                         int seedTriangle, const LatticeParams& params, Lattice& out);

}  // namespace palpa::core
