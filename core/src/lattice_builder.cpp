#include "palpa/core/lattice_builder.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace palpa::core {

int Lattice::fixedCount() const {
  return static_cast<int>(std::count(fixed.begin(), fixed.end(), std::uint8_t{1}));
}

int Lattice::nodeAt(const Eigen::Vector3i& g) const {
  if (g.minCoeff() < 0 || g.maxCoeff() > grid.cells) return -1;
  return nodeOfGridNode[grid.nodeId(g)];
}

Lattice assembleLattice(const RegionGrid& grid, std::span<const Eigen::Vector3i> cells,
                        double springConstant, double density, double bodyWeight) {
  const std::vector<Eigen::Vector3i> levelCells(cells.begin(), cells.end());
  const std::vector<double> weights(cells.size(), 1.0);
  return assembleGradedLattice(std::span<const RegionGrid>(&grid, 1),
                               std::span<const std::vector<Eigen::Vector3i>>(&levelCells, 1),
                               std::span<const std::vector<double>>(&weights, 1), springConstant,
                               density, bodyWeight);
}

int Lattice::locate(const Eigen::Vector3d& p, Eigen::Vector3d& rst) const {
  // Parameters within this of a cell face count as on it [in units of L].
  constexpr double kOnFace = 1e-9;
  for (const LatticeLevel& level : levels) {
    const RegionGrid& g = level.grid;
    const Eigen::Vector3d u = (p - g.origin) / g.cellSize;
    // The cell below u, or one beside it where u lies on a face and that one is absent.
    Eigen::Vector3i base, alternative;
    for (int k = 0; k < 3; ++k) {
      base[k] = static_cast<int>(std::floor(u[k]));
      const double frac = u[k] - base[k];
      alternative[k] =
          frac < kOnFace ? base[k] - 1 : (frac > 1.0 - kOnFace ? base[k] + 1 : base[k]);
    }
    for (int combo = 0; combo < 8; ++combo) {
      Eigen::Vector3i c;
      for (int k = 0; k < 3; ++k) c[k] = (combo >> k) & 1 ? alternative[k] : base[k];
      if (c.minCoeff() < 0 || c.maxCoeff() >= g.cells) continue;
      const int cell = level.cellOfGrid[g.cellId(c)];
      if (cell < 0) continue;
      rst = (u - c.cast<double>()).cwiseMax(0.0).cwiseMin(1.0);
      return cell;
    }
  }
  return -1;
}

Lattice assembleGradedLattice(std::span<const RegionGrid> grids,
                              std::span<const std::vector<Eigen::Vector3i>> cells,
                              std::span<const std::vector<double>> weights, double springConstant,
                              double density, double bodyWeight) {
  Lattice lattice;
  const RegionGrid& fine = grids[0];
  lattice.grid = fine;
  lattice.springConstant = springConstant;
  const int levelCount = static_cast<int>(grids.size());
  // Every node is named by its coordinates on the level-0 grid, which all levels align to.
  auto offsetOf = [&](int level) {
    const Eigen::Vector3d o = (grids[level].origin - fine.origin) / fine.cellSize;
    return Eigen::Vector3i(o.array().round().cast<int>());
  };
  auto fineCoord = [&](int level, const Eigen::Vector3i& g) {
    return Eigen::Vector3i(offsetOf(level) + g * (1 << level));
  };
  auto key = [](const Eigen::Vector3i& f) {
    return (static_cast<std::int64_t>(f.x() + (1 << 20)) << 42) |
           (static_cast<std::int64_t>(f.y() + (1 << 20)) << 21) |
           static_cast<std::int64_t>(f.z() + (1 << 20));
  };
  auto cornerOf = [](const Eigen::Vector3i& cell, int c) {
    return Eigen::Vector3i(cell + Eigen::Vector3i(c & 1, (c >> 1) & 1, (c >> 2) & 1));
  };
  // Level-0 nodes first, in grid order, so that `nodeOfGridNode` and neighbours stay simple.
  lattice.nodeOfGridNode.assign(fine.nodeCount(), -1);
  for (const Eigen::Vector3i& cell : cells[0]) {
    for (int c = 0; c < 8; ++c) lattice.nodeOfGridNode[fine.nodeId(cornerOf(cell, c))] = 0;
  }
  std::unordered_map<std::int64_t, int> nodeOf;
  std::vector<Eigen::Vector3i> nodeFine;
  const int side = fine.nodesPerSide();
  for (int id = 0; id < fine.nodeCount(); ++id) {
    if (lattice.nodeOfGridNode[id] != 0) continue;
    const Eigen::Vector3i g(id % side, (id / side) % side, id / (side * side));
    lattice.nodeOfGridNode[id] = static_cast<int>(nodeFine.size());
    nodeOf.emplace(key(g), static_cast<int>(nodeFine.size()));
    nodeFine.push_back(g);
  }
  for (int level = 1; level < levelCount; ++level) {
    for (const Eigen::Vector3i& cell : cells[level]) {
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3i f = fineCoord(level, cornerOf(cell, c));
        if (nodeOf.emplace(key(f), static_cast<int>(nodeFine.size())).second) {
          nodeFine.push_back(f);
        }
      }
    }
  }
  const int count = static_cast<int>(nodeFine.size());
  lattice.restPositions.resize(3, count);
  lattice.nodeGrid = nodeFine;
  lattice.nodeMass.assign(count, 0.0);
  lattice.fixed.assign(count, 0);
  for (int node = 0; node < count; ++node) {
    lattice.restPositions.col(node) = fine.nodePosition(nodeFine[node]);
  }

  // Cells, masses and the 28 springs of each, copies on one node pair summed.
  std::unordered_map<std::int64_t, int> springOf;
  for (int level = 0; level < levelCount; ++level) {
    LatticeLevel out;
    out.grid = grids[level];
    out.cellOfGrid.assign(grids[level].cellCount(), -1);
    const double size = grids[level].cellSize;
    const double k = springConstant * (1 << level);
    for (size_t index = 0; index < cells[level].size(); ++index) {
      const Eigen::Vector3i& cell = cells[level][index];
      const double weight = weights[level][index];
      out.cellOfGrid[grids[level].cellId(cell)] = lattice.cellCount();
      std::array<int, 8> corners{};
      for (int c = 0; c < 8; ++c) {
        corners[c] = nodeOf.at(key(fineCoord(level, cornerOf(cell, c))));
        lattice.nodeMass[corners[c]] += weight * density * size * size * size / 8.0;
      }
      lattice.cellNodes.push_back(corners);
      lattice.cellGrid.push_back(cell);
      lattice.cellLevel.push_back(static_cast<std::uint8_t>(level));
      lattice.cellWeight.push_back(weight);
      // All 28 pairs of the 8 corners: 12 edges, 12 face diagonals, 4 body diagonals.
      for (int a = 0; a < 8; ++a) {
        for (int b = a + 1; b < 8; ++b) {
          const int i = std::min(corners[a], corners[b]);
          const int j = std::max(corners[a], corners[b]);
          const auto [it, added] = springOf.emplace(static_cast<std::int64_t>(i) * count + j,
                                                    static_cast<int>(lattice.springs.size()));
          if (added) {
            Spring s;
            s.i = i;
            s.j = j;
            s.restLength = size * (cornerOf(cell, b) - cornerOf(cell, a)).cast<double>().norm();
            lattice.springs.push_back(s);
          }
          // Corners a and b differ in one bit per axis they are apart: three for a body diagonal.
          const bool body = std::popcount(static_cast<unsigned>(a ^ b)) == 3;
          Spring& s = lattice.springs[it->second];
          s.stiffness += (body ? bodyWeight : 1.0) * k * weight;
          ++s.multiplicity;
        }
      }
    }
    lattice.levels.push_back(std::move(out));
  }
  std::sort(lattice.springs.begin(), lattice.springs.end(),
            [](const Spring& a, const Spring& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });

  // Hanging nodes: a corner of a level-l cell on the edge or face of a level-(l+1) cell that
  // is not one of its corners follows that cell's edge or face.
  std::vector<std::uint8_t> isHanging(count, 0);
  for (int level = 0; level + 1 < levelCount; ++level) {
    const LatticeLevel& coarse = lattice.levels[level + 1];
    const Eigen::Vector3i offset = offsetOf(level + 1);
    const int spacing = 1 << (level + 1);
    for (int c = 0; c < lattice.cellCount(); ++c) {
      if (lattice.cellLevel[c] != level) continue;
      for (const int node : lattice.cellNodes[c]) {
        if (isHanging[node]) continue;
        const Eigen::Vector3i rel = nodeFine[node] - offset;
        Eigen::Vector3i half, base;  // per axis: on a coarse mid-point, and the coarse index
        for (int axis = 0; axis < 3; ++axis) {
          const int q =
              rel[axis] >= 0 ? rel[axis] / spacing : -((-rel[axis] + spacing - 1) / spacing);
          base[axis] = q;
          half[axis] = rel[axis] - q * spacing != 0;
        }
        if (half.sum() == 0 || half.sum() == 3) continue;
        // A coarse cell holding the point on its boundary: the axes at a coarse node may
        // belong to the cell above or below.
        int holder = -1;
        Eigen::Vector3i holderCell;
        for (int option = 0; option < 8 && holder < 0; ++option) {
          Eigen::Vector3i cell = base;
          bool valid = true;
          for (int axis = 0; axis < 3; ++axis) {
            if (!((option >> axis) & 1)) continue;
            valid = valid && !half[axis];
            --cell[axis];
          }
          if (!valid || cell.minCoeff() < 0 || cell.maxCoeff() >= coarse.grid.cells) continue;
          holder = coarse.cellOfGrid[coarse.grid.cellId(cell)];
          holderCell = cell;
        }
        if (holder < 0) continue;
        HangingNode h;
        h.node = node;
        const int masters = 1 << half.sum();
        for (int m = 0; m < masters; ++m) {
          Eigen::Vector3i corner = base;
          int bit = 0;
          for (int axis = 0; axis < 3; ++axis) {
            if (half[axis] && ((m >> bit++) & 1)) ++corner[axis];
          }
          const Eigen::Vector3i local = corner - holderCell;
          h.masters[h.count] = lattice.cellNodes[holder][local.x() + 2 * local.y() + 4 * local.z()];
          h.weights[h.count] = 1.0 / masters;
          ++h.count;
        }
        isHanging[node] = 1;
        lattice.hanging.push_back(h);
      }
    }
  }
  return lattice;
}

std::vector<RegionGrid> gradedGrids(const Eigen::Vector3d& operationPoint, double cellSize,
                                    int cells, int maxLevels, const Eigen::AlignedBox3d& bounds,
                                    double maxCellSize) {
  // Boxes in level-l cells relative to the operation point: [lo, hi), both even so that the
  // next level's cells tile them.
  const int n = std::max(4, (cells + 3) / 4 * 4);
  Eigen::Vector3i lo = Eigen::Vector3i::Constant(-n / 2), hi = Eigen::Vector3i::Constant(n / 2);
  std::vector<RegionGrid> grids;
  const int levels = std::max(1, maxLevels);
  for (int level = 0; level < levels; ++level) {
    const double size = cellSize * (1 << level);
    const bool last = level + 1 == levels || 2.0 * size > maxCellSize * (1.0 + 1e-9);
    if (level > 0) {
      lo = lo / 2 - Eigen::Vector3i::Constant(n / 4);
      hi = hi / 2 + Eigen::Vector3i::Constant(n / 4);
    }
    if (last) {
      // The coarsest level covers the object whole (within 4 n of its cells each way), with
      // a cell to spare, so that no face of its box lies on the object's surface (where
      // its nodes would count as inside, and be fixed).
      const Eigen::Vector3d a = (bounds.min() - operationPoint) / size;
      const Eigen::Vector3d b = (bounds.max() - operationPoint) / size;
      for (int k = 0; k < 3; ++k) {
        const int far = 4 * n;
        const int below = 2 * static_cast<int>(std::floor(0.5 * a[k])) - 2;
        const int above = 2 * static_cast<int>(std::ceil(0.5 * b[k])) + 2;
        lo[k] = std::max(-far, std::min(lo[k], below));
        hi[k] = std::min(far, std::max(hi[k], above));
      }
    }
    RegionGrid grid;
    grid.cellSize = size;
    const Eigen::Vector3i extent = hi - lo;
    grid.cells = extent.maxCoeff();
    hi = lo + Eigen::Vector3i::Constant(grid.cells);
    grid.origin = operationPoint + size * lo.cast<double>();
    grid.operationNode = -lo;
    grids.push_back(grid);
    if (last || grid.box().contains(bounds)) break;
  }
  return grids;
}

namespace {

// The coarsest cells a graded lattice may have [mm].
double coarsestCellSize(const LatticeSettings& settings) {
  return settings.maxCellSize_mm > 0.0 ? settings.maxCellSize_mm : settings.cellSize_mm;
}

}  // namespace

int maxLatticeNodes(const LatticeParams& params, const Eigen::AlignedBox3d& bounds) {
  if (params.boundary == RegionBoundary::Fixed) {
    const int side = params.cells + 1;
    return side * side * side;
  }
  // Every level but the coarsest has at most (n + 1)^3 nodes; the coarsest at most the
  // object's box in its cells (four more each way for the alignment and the spare cell),
  // and (8 n + 1)^3.
  const int n = std::max(4, (params.cells + 3) / 4 * 4);
  const int levels = std::max(1, params.maxLevels);
  double coarsest = params.cellSize_mm;
  for (int level = 1; level < levels && 2.0 * coarsest <= coarsestCellSize(params) * (1.0 + 1e-9);
       ++level) {
    coarsest *= 2.0;
  }
  long far = 1;
  for (int k = 0; k < 3; ++k) {
    const double extent = bounds.isEmpty() ? 0.0 : bounds.sizes()[k];
    far *= std::min<long>(8 * n, static_cast<long>(std::ceil(extent / coarsest)) + 8) + 1;
  }
  const int side = n + 1;
  return static_cast<int>((levels - 1) * side * side * side + far);
}

BuildReport buildLattice(const MeshBvh& bvh, const Eigen::Vector3d& operationPoint,
                         int seedTriangle, const LatticeParams& params, Lattice& out) {
  BuildReport report;
  const bool graded = params.boundary == RegionBoundary::Graded;
  const std::vector<RegionGrid> grids =
      graded ? gradedGrids(operationPoint, params.cellSize_mm, params.cells, params.maxLevels,
                           bvh.mesh().bounds(), coarsestCellSize(params))
             : std::vector<RegionGrid>{
                   makeRegionGrid(operationPoint, params.cellSize_mm, params.cells)};
  const int levelCount = static_cast<int>(grids.size());
  std::vector<std::vector<Eigen::Vector3i>> cells(levelCount);
  std::vector<std::vector<double>> weights(levelCount);
  std::vector<std::vector<std::uint8_t>> interior(levelCount);
  for (int level = 0; level < levelCount; ++level) {
    const RegionGrid& grid = grids[level];
    std::vector<int> marked = params.selection == SelectionMode::Walk
                                  ? walkRegion(bvh.mesh(), grid, seedTriangle)
                                  : selectByDistance(bvh, grid);
    if (marked.empty()) continue;
    const CellSelection selection = selectCells(bvh, grid, marked);
    report.surfaceCells += selection.surfaceCells;
    report.interiorCells += selection.interiorCells;
    report.windingQueries += selection.windingQueries;
    // The surface the lattice carries: level 0's region, or in a graded lattice the outermost
    // level's, which holds the finer ones'.
    if (level == 0 || graded) report.marked = std::move(marked);
    // The finer level's box, in this level's cells: those cells are refined, not laid.
    Eigen::AlignedBox3i finer;
    if (level > 0) {
      const Eigen::Vector3d lo = (grids[level - 1].origin - grid.origin) / grid.cellSize;
      finer.min() = lo.array().round().cast<int>();
      finer.max() = finer.min() + Eigen::Vector3i::Constant(grids[level - 1].cells / 2 - 1);
    }
    for (int id = 0; id < grid.cellCount(); ++id) {
      const CellKind kind = selection.kind[id];
      if (kind != CellKind::Surface && kind != CellKind::Interior) continue;
      const Eigen::Vector3i c = grid.cellAt(id);
      if (level > 0 && finer.contains(c)) continue;
      double weight = 1.0;
      if (graded && params.insideWeights && kind == CellKind::Surface) {
        // The inside fraction from the winding number at the centres of the 8 octants.
        int inside = 0;
        for (int o = 0; o < 8; ++o) {
          const Eigen::Vector3d q =
              grid.nodePosition(c) + grid.cellSize * Eigen::Vector3d(0.25 + 0.5 * (o & 1),
                                                                     0.25 + 0.5 * ((o >> 1) & 1),
                                                                     0.25 + 0.5 * ((o >> 2) & 1));
          inside += bvh.windingNumber(q) >= 0.5;
        }
        report.windingQueries += 8;
        weight = std::max(0.125, inside / 8.0);
      }
      cells[level].push_back(c);
      weights[level].push_back(weight);
      interior[level].push_back(kind == CellKind::Interior);
    }
  }
  report.markedTriangles = static_cast<int>(report.marked.size());
  if (report.marked.empty()) {
    report.status = BuildStatus::NoSurface;
    return report;
  }
  if (cells[0].empty()) {
    report.status = BuildStatus::NoCells;
    return report;
  }
  // Levels beyond the last with cells add nothing.
  int used = levelCount;
  while (used > 1 && cells[used - 1].empty()) --used;
  Lattice lattice =
      assembleGradedLattice(std::span<const RegionGrid>(grids.data(), used),
                            std::span<const std::vector<Eigen::Vector3i>>(cells.data(), used),
                            std::span<const std::vector<double>>(weights.data(), used),
                            params.springConstant_mNpmm, params.density_kgpmm3, params.bodyWeight);
  lattice.volumeModulus_kPa = params.volumeModulus_kPa;
  lattice.springLaw = params.springLaw;
  report.levels = used;
  report.hangingNodes = static_cast<int>(lattice.hanging.size());
  lattice.operationNode = lattice.nodeAt(grids[0].operationNode);
  if (lattice.operationNode < 0) {
    report.status = BuildStatus::NoCells;
    return report;
  }

  // Fixed: nodes on the outermost box's faces that lie inside the object, where the lattice
  // cuts it. A corner of an interior cell is inside; others are asked the winding number.
  const RegionGrid& outer = grids[used - 1];
  const Eigen::Vector3d outerOffset = (outer.origin - grids[0].origin) / grids[0].cellSize;
  const int spacing = 1 << (used - 1);
  std::vector<std::uint8_t> interiorCorner(lattice.nodeCount(), 0);
  for (int c = 0, level = 0, index = 0; c < lattice.cellCount(); ++c, ++index) {
    while (index >= static_cast<int>(cells[level].size())) {
      ++level;
      index = 0;
    }
    if (!interior[level][index]) continue;
    for (const int node : lattice.cellNodes[c]) interiorCorner[node] = 1;
  }
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    const Eigen::Vector3i rel =
        lattice.nodeGrid[node] - Eigen::Vector3i(outerOffset.array().round().cast<int>());
    const bool onOuterFace =
        (rel.array() == 0).any() || (rel.array() == outer.cells * spacing).any();
    if (!onOuterFace) continue;
    if (interiorCorner[node]) {
      lattice.fixed[node] = 1;
      continue;
    }
    ++report.windingQueries;
    lattice.fixed[node] = bvh.windingNumber(lattice.restPositions.col(node)) >= 0.5;
  }
  for (const HangingNode& h : lattice.hanging) lattice.fixed[h.node] = 0;
  if (lattice.fixedCount() == 0 && !params.supported) {
    // The region holds the whole object, so nothing holds it in place: anchor the far side,
    // the nodes within half a cell of the largest distance from the operation point.
    report.status = BuildStatus::WholeObject;
    double farthest = 0.0;
    for (int node = 0; node < lattice.nodeCount(); ++node) {
      farthest = std::max(farthest, (lattice.restPositions.col(node) - operationPoint).norm());
    }
    for (int node = 0; node < lattice.nodeCount(); ++node) {
      const double r = (lattice.restPositions.col(node) - operationPoint).norm();
      lattice.fixed[node] = r >= farthest - 0.5 * outer.cellSize;
    }
    for (const HangingNode& h : lattice.hanging) lattice.fixed[h.node] = 0;
  }
  lattice.fixed[lattice.operationNode] = 0;
  out = std::move(lattice);
  return report;
}

}  // namespace palpa::core
