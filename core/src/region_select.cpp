#include "palpa/core/region_select.h"

#include <algorithm>
#include <deque>

#include "palpa/core/geometry_kernels.h"

namespace palpa::core {
namespace {

// Tolerance for touching [mm]: a triangle through a grid node must count for every cell
// around that node, whatever the rounding.
constexpr double kTouch = 1e-9;

// Overlap with the box grown by `margin` on every side (shrunk where negative).
bool overlapsBox(const TriangleMesh& mesh, int t, const Eigen::AlignedBox3d& box, double margin) {
  const Eigen::Vector3d half = 0.5 * box.sizes() + Eigen::Vector3d::Constant(margin);
  return triangleBoxOverlap(box.center(), half, mesh.corner(t, 0), mesh.corner(t, 1),
                            mesh.corner(t, 2));
}

// Calls f(cell, strict) for every region cell that triangle t overlaps; strict is false when
// the triangle only touches the cell's boundary.
template <class F>
void forCellsOfTriangle(const TriangleMesh& mesh, const RegionGrid& grid, int t, F&& f) {
  Eigen::AlignedBox3d triBox;
  for (int c = 0; c < 3; ++c) triBox.extend(mesh.corner(t, c));
  const Eigen::Vector3d lo = (triBox.min() - grid.origin) / grid.cellSize;
  const Eigen::Vector3d hi = (triBox.max() - grid.origin) / grid.cellSize;
  Eigen::Vector3i first, last;
  for (int k = 0; k < 3; ++k) {
    first[k] = std::clamp(static_cast<int>(std::floor(lo[k] - 1e-9)), 0, grid.cells - 1);
    last[k] = std::clamp(static_cast<int>(std::floor(hi[k] + 1e-9)), 0, grid.cells - 1);
  }
  if (first == last) {
    // Small triangles: the whole bounding box inside one cell's interior is a strict overlap.
    const Eigen::AlignedBox3d box = grid.cellBox(first);
    if ((triBox.min() - box.min()).minCoeff() > kTouch &&
        (box.max() - triBox.max()).minCoeff() > kTouch) {
      f(grid.cellId(first), true);
      return;
    }
  }
  for (int z = first.z(); z <= last.z(); ++z) {
    for (int y = first.y(); y <= last.y(); ++y) {
      for (int x = first.x(); x <= last.x(); ++x) {
        const Eigen::Vector3i cell(x, y, z);
        const Eigen::AlignedBox3d box = grid.cellBox(cell);
        if (overlapsBox(mesh, t, box, -kTouch)) {
          f(grid.cellId(cell), true);
        } else if (overlapsBox(mesh, t, box, kTouch)) {
          f(grid.cellId(cell), false);
        }
      }
    }
  }
}

// The region grown by the touching tolerance, so that surface lying on its faces counts.
Eigen::AlignedBox3d touchingBox(const RegionGrid& grid) {
  Eigen::AlignedBox3d box = grid.box();
  box.extend(box.min() - Eigen::Vector3d::Constant(kTouch));
  box.extend(box.max() + Eigen::Vector3d::Constant(kTouch));
  return box;
}

// Calls f(neighbour id) for the up to six cells that share a face with cell `id`.
template <class F>
void forFaceNeighbours(const RegionGrid& grid, int id, F&& f) {
  const Eigen::Vector3i c = grid.cellAt(id);
  for (int axis = 0; axis < 3; ++axis) {
    for (const int step : {-1, 1}) {
      Eigen::Vector3i nb = c;
      nb[axis] += step;
      if (nb[axis] >= 0 && nb[axis] < grid.cells) f(grid.cellId(nb));
    }
  }
}

}  // namespace

std::vector<int> walkRegion(const TriangleMesh& mesh, const RegionGrid& grid, int seedTriangle) {
  std::vector<int> marked;
  if (seedTriangle < 0 || seedTriangle >= mesh.triangleCount()) return marked;
  const Eigen::AlignedBox3d region = grid.box();
  std::vector<std::uint8_t> seen(mesh.triangleCount(), 0);  // 1 seen, 2 marked
  std::vector<int> queue{seedTriangle};
  seen[seedTriangle] = 1;
  while (!queue.empty()) {
    const int t = queue.back();
    queue.pop_back();
    Eigen::AlignedBox3d triBox;
    for (int c = 0; c < 3; ++c) triBox.extend(mesh.corner(t, c));
    if (!region.contains(triBox)) {
      // Most neighbours met at the region's edge are clear of it: the box test settles them.
      if (!triBox.intersects(region) || !overlapsBox(mesh, t, region, kTouch)) continue;
    }
    seen[t] = 2;
    for (int c = 0; c < 3; ++c) {
      for (const int next : mesh.trianglesOfVertex(mesh.triangles()(c, t))) {
        if (!seen[next]) {
          seen[next] = 1;
          queue.push_back(next);
        }
      }
    }
  }
  // Sorted by a scan of the flags: cheaper than sorting tens of thousands of ids.
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    if (seen[t] == 2) marked.push_back(t);
  }
  return marked;
}

std::vector<int> selectByDistance(const MeshBvh& bvh, const RegionGrid& grid) {
  std::vector<int> out;
  bvh.trianglesInBox(touchingBox(grid), out);
  std::vector<std::uint8_t> in(bvh.mesh().triangleCount(), 0);
  for (const int t : out) in[t] = 1;
  out.clear();
  for (int t = 0; t < bvh.mesh().triangleCount(); ++t) {
    if (in[t]) out.push_back(t);
  }
  return out;
}

CellSelection selectCells(const MeshBvh& bvh, const RegionGrid& grid,
                          std::span<const int> markedTriangles) {
  const TriangleMesh& mesh = bvh.mesh();
  CellSelection result;
  result.kind.assign(grid.cellCount(), CellKind::Empty);
  // A cell that marked surface crosses is a surface cell. One that it only touches on a face
  // (a flat side lying on the grid) is one only when it lies inside, so that cells sitting
  // wholly in the air on top of a flat face stay out.
  std::vector<std::uint8_t> touched(grid.cellCount(), 0);
  for (const int t : markedTriangles) {
    forCellsOfTriangle(mesh, grid, t, [&](int id, bool strict) {
      if (strict) {
        result.kind[id] = CellKind::Surface;
      } else {
        touched[id] = 1;
      }
    });
  }
  for (int id = 0; id < grid.cellCount(); ++id) {
    if (!touched[id] || result.kind[id] == CellKind::Surface) continue;
    ++result.windingQueries;
    if (bvh.windingNumber(grid.cellBox(grid.cellAt(id)).center()) >= 0.5) {
      result.kind[id] = CellKind::Surface;
    }
  }
  // Surface that was not marked separates inside from outside just as well, but its cells
  // stay out of the model.
  std::vector<std::uint8_t> isMarked(mesh.triangleCount(), 0);
  for (const int t : markedTriangles) isMarked[t] = 1;
  std::vector<int> all;
  bvh.trianglesInBox(touchingBox(grid), all);  // in tree order: the order does not matter here
  for (const int t : all) {
    if (isMarked[t]) continue;
    forCellsOfTriangle(mesh, grid, t, [&](int id, bool strict) {
      if (strict && result.kind[id] == CellKind::Empty) result.kind[id] = CellKind::Foreign;
    });
  }

  // Surface-free components (6-connected), labelled lazily: on a closed mesh one winding
  // query decides a whole component.
  const bool closed = mesh.isClosed();
  std::vector<int> component(grid.cellCount(), -1);
  std::vector<signed char> componentInside;
  std::vector<int> stack;
  auto inside = [&](int id) -> bool {
    if (!closed) {
      ++result.windingQueries;
      return bvh.windingNumber(grid.cellBox(grid.cellAt(id)).center()) >= 0.5;
    }
    if (component[id] < 0) {
      const int label = static_cast<int>(componentInside.size());
      ++result.windingQueries;
      componentInside.push_back(bvh.windingNumber(grid.cellBox(grid.cellAt(id)).center()) >= 0.5);
      stack.assign(1, id);
      component[id] = label;
      while (!stack.empty()) {
        const int cell = stack.back();
        stack.pop_back();
        forFaceNeighbours(grid, cell, [&](int nid) {
          if (result.kind[nid] != CellKind::Empty || component[nid] >= 0) return;
          component[nid] = label;
          stack.push_back(nid);
        });
      }
    }
    return componentInside[component[id]] != 0;
  };

  // Grow interior cells from the surface cells.
  std::deque<int> frontier;
  for (int id = 0; id < grid.cellCount(); ++id) {
    if (result.kind[id] == CellKind::Surface) {
      ++result.surfaceCells;
      frontier.push_back(id);
    }
  }
  std::vector<std::uint8_t> rejected(grid.cellCount(), 0);
  while (!frontier.empty()) {
    const int cell = frontier.front();
    frontier.pop_front();
    forFaceNeighbours(grid, cell, [&](int nid) {
      if (result.kind[nid] != CellKind::Empty || rejected[nid]) return;
      if (inside(nid)) {
        result.kind[nid] = CellKind::Interior;
        ++result.interiorCells;
        frontier.push_back(nid);
      } else {
        rejected[nid] = 1;
      }
    });
  }
  return result;
}

}  // namespace palpa::core
