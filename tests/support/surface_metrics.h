#pragma once

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "palpa/core/surface_model.h"

namespace palpa::test {

// Every triangle of the region keeps its orientation: deformed and rest normals agree.
inline int flippedTriangles(const core::SurfaceModel& surface) {
  const core::TriangleMesh& mesh = surface.mesh();
  const Eigen::Matrix3Xd& x = surface.positions();
  int flipped = 0;
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const Eigen::Vector3i tri = mesh.triangles().col(t);
    const Eigen::Vector3d n0 = (mesh.vertex(tri[1]) - mesh.vertex(tri[0]))
                                   .cross(mesh.vertex(tri[2]) - mesh.vertex(tri[0]));
    const Eigen::Vector3d n1 = (x.col(tri[1]) - x.col(tri[0])).cross(x.col(tri[2]) - x.col(tri[0]));
    flipped += n0.dot(n1) <= 0.0;
  }
  return flipped;
}

// The largest distance between a deformed triangle's centroid and where the lattice's
// deformation field puts that material point [mm]. Flat facets too large for the cells cut
// the corners of the smooth field: that is the tent.
inline double largestChordError(const core::Lattice& lattice, const core::SurfaceModel& surface,
                                bool onlyFollowingTriangles = false) {
  const core::TriangleMesh& mesh = surface.mesh();
  const Eigen::Matrix3Xd& x = surface.positions();
  std::map<int, int> cellOfGrid;
  for (int c = 0; c < lattice.cellCount(); ++c)
    cellOfGrid[lattice.grid.cellId(lattice.cellGrid[c])] = c;
  std::vector<std::uint8_t> embedded(mesh.vertexCount(), 0);
  for (const int v : surface.movedVertices()) embedded[v] = 1;
  double largest = 0.0;
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const Eigen::Vector3i tri = mesh.triangles().col(t);
    // Optionally only triangles whose corners all follow the lattice.
    if (onlyFollowingTriangles && !(embedded[tri[0]] && embedded[tri[1]] && embedded[tri[2]]))
      continue;
    const Eigen::Vector3d rest =
        (mesh.vertex(tri[0]) + mesh.vertex(tri[1]) + mesh.vertex(tri[2])) / 3.0;
    const Eigen::Vector3d now = (x.col(tri[0]) + x.col(tri[1]) + x.col(tri[2])) / 3.0;
    const Eigen::Vector3d u = (rest - lattice.grid.origin) / lattice.grid.cellSize;
    const Eigen::Vector3i g(std::floor(u.x()), std::floor(u.y()), std::floor(u.z() - 1e-9));
    if (g.minCoeff() < 0 || g.maxCoeff() >= lattice.grid.cells) continue;
    const auto cell = cellOfGrid.find(lattice.grid.cellId(g));
    if (cell == cellOfGrid.end()) continue;
    const Eigen::Vector3d field = surface.evaluate(cell->second, u - g.cast<double>());
    largest = std::max(largest, (now - field).norm());
  }
  return largest;
}

}  // namespace palpa::test
