#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <vector>

#include "palpa/core/triangle_mesh.h"

namespace palpa::core {

// A mesh as the lists that subdivideRegion edits, with a mark per triangle.
struct RegionMesh {
  std::vector<Eigen::Vector3d> points;  // [mm]
  std::vector<Eigen::Vector3i> triangles;
  std::vector<std::uint8_t> marked;  // per triangle: 1 in the region
};
// `mesh` as lists, with the triangles `marked` (ids into it) marked.
RegionMesh regionMeshOf(const TriangleMesh& mesh, std::span<const int> marked = {});
TriangleMesh meshOf(const RegionMesh& region);

struct SubdivisionReport {
  int splitEdges = 0;
  int addedTriangles = 0;
};

// Paper sec. 4: triangles larger than the cells cannot follow the lattice, so before
// embedding, every edge of a marked triangle longer than maxEdge [mm] is split at its
// midpoint, longest first, until none is. Each triangle on a split edge is split with it
// (marked or not), which keeps the mesh conforming and manifold; the rest of the mesh is left
// as it was. New triangles are appended; a child stays marked only while it still overlaps
// the region, so that a huge triangle is refined where the lattice is and not beyond.
SubdivisionReport subdivideRegion(std::vector<Eigen::Vector3d>& positions,
                                  std::vector<Eigen::Vector3i>& triangles,
                                  std::vector<std::uint8_t>& marked, double maxEdge_mm,
                                  const Eigen::AlignedBox3d& region);

}  // namespace palpa::core
