#pragma once

#include <limits>
#include <vector>

#include "palpa/core/triangle_mesh.h"

namespace palpa::core {

struct ClosestPoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  int triangle = -1;
  double distance = std::numeric_limits<double>::infinity();  // [mm]
};

// A bounding-volume hierarchy over a mesh's triangles, built once per mesh. It answers the
// queries of the grasp start: closest surface point, nearest vertex, triangles in a box, and
// the generalized winding number for inside/outside (Jacobson et al. 2013), evaluated
// hierarchically with a dipole far field (Barill et al. 2018) so a query costs O(log n).
// The mesh must outlive the tree.
class MeshBvh {
 public:
  explicit MeshBvh(const TriangleMesh& mesh);

  ClosestPoint closestPoint(const Eigen::Vector3d& q) const;
  int nearestVertex(const Eigen::Vector3d& q) const;
  // Appends the triangles that overlap the box (exact test).
  void trianglesInBox(const Eigen::AlignedBox3d& box, std::vector<int>& out) const;
  // Generalized winding number: ~1 inside a closed CCW mesh, ~0 outside, and a smooth value
  // in between near holes of an open mesh. Far nodes use their dipole alone, so the result
  // is within a few 1e-2 of windingNumberExact (measured: up to 4e-2 on closed meshes, 7e-2
  // near the rim of an open one): ample for the inside test at 1/2, not a precise value.
  double windingNumber(const Eigen::Vector3d& q) const;
  // The same by summing every triangle: O(n), for tests and small meshes.
  double windingNumberExact(const Eigen::Vector3d& q) const;

  const TriangleMesh& mesh() const { return *m_mesh; }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    Eigen::Vector3d dipoleCenter = Eigen::Vector3d::Zero();  // area-weighted centroid [mm]
    Eigen::Vector3d dipole = Eigen::Vector3d::Zero();        // sum of area normals [mm^2]
    double radius = 0.0;     // from dipoleCenter to the farthest box corner [mm]
    int first = 0;           // leaf: first entry in m_order; inner: right child
    int count = 0;           // leaf: #triangles; inner: 0 (left child = this + 1)
    int begin = 0, end = 0;  // the node's triangles are m_order[begin, end)
  };

  int build(int begin, int end, std::vector<Eigen::Vector3d>& centroids);
  double windingOfNode(int node, const Eigen::Vector3d& q) const;

  const TriangleMesh* m_mesh;
  std::vector<Node> m_nodes;
  std::vector<int> m_order;  // triangle indices, grouped by leaf
};

}  // namespace palpa::core
