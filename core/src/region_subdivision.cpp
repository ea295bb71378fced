#include "palpa/core/region_subdivision.h"

#include <algorithm>
#include <queue>
#include <tuple>

#include "palpa/core/geometry_kernels.h"

namespace palpa::core {

SubdivisionReport subdivideRegion(std::vector<Eigen::Vector3d>& positions,
                                  std::vector<Eigen::Vector3i>& triangles,
                                  std::vector<std::uint8_t>& marked, double maxEdge,
                                  const Eigen::AlignedBox3d& region) {
  SubdivisionReport report;
  const Eigen::Vector3d center = region.center();
  const Eigen::Vector3d half = 0.5 * region.sizes() + Eigen::Vector3d::Constant(1e-9);
  auto inRegion = [&](const Eigen::Vector3i& tri) {
    return triangleBoxOverlap(center, half, positions[tri[0]], positions[tri[1]],
                              positions[tri[2]]);
  };
  const double limit = maxEdge * maxEdge;
  using Edge = std::tuple<double, int, int>;  // squared length, endpoints
  std::priority_queue<Edge> queue;
  auto offer = [&](int a, int b) {
    const double l = (positions[a] - positions[b]).squaredNorm();
    if (l > limit) queue.emplace(l, std::min(a, b), std::max(a, b));
  };
  for (size_t t = 0; t < triangles.size(); ++t) {
    if (!marked[t]) continue;
    for (int c = 0; c < 3; ++c) offer(triangles[t][c], triangles[t][(c + 1) % 3]);
  }
  if (queue.empty()) return report;

  std::vector<std::vector<int>> around(positions.size());  // vertex -> triangles
  for (size_t t = 0; t < triangles.size(); ++t) {
    for (int c = 0; c < 3; ++c) around[triangles[t][c]].push_back(static_cast<int>(t));
  }
  std::vector<int> onEdge;
  while (!queue.empty()) {
    const auto [length, a, b] = queue.top();
    queue.pop();
    onEdge.clear();
    for (const int t : around[a]) {
      const Eigen::Vector3i& tri = triangles[t];
      if (tri[0] == b || tri[1] == b || tri[2] == b) onEdge.push_back(t);
    }
    if (onEdge.empty()) continue;  // already split from its other side
    const int m = static_cast<int>(positions.size());
    positions.push_back(0.5 * (positions[a] + positions[b]));
    around.emplace_back();
    ++report.splitEdges;
    for (const int t : onEdge) {
      // Rotate so that the split edge is (v0, v1) in the triangle's own winding.
      Eigen::Vector3i tri = triangles[t];
      while (!((tri[0] == a && tri[1] == b) || (tri[0] == b && tri[1] == a))) {
        tri = Eigen::Vector3i(tri[1], tri[2], tri[0]);
      }
      const int v0 = tri[0], v1 = tri[1], c = tri[2];
      const int child = static_cast<int>(triangles.size());
      const bool wasMarked = marked[t] != 0;
      triangles[t] = Eigen::Vector3i(v0, m, c);
      triangles.emplace_back(m, v1, c);
      marked[t] = wasMarked && inRegion(triangles[t]);
      marked.push_back(wasMarked && inRegion(triangles[child]));
      ++report.addedTriangles;
      std::replace(around[v1].begin(), around[v1].end(), t, child);
      around[c].push_back(child);
      around[m].push_back(t);
      around[m].push_back(child);
      if (marked[t]) {
        offer(v0, m);
        offer(m, c);
      }
      if (marked[child]) {
        offer(m, v1);
        offer(m, c);
        offer(v1, c);
      }
    }
  }
  return report;
}

RegionMesh regionMeshOf(const TriangleMesh& mesh, std::span<const int> marked) {
  RegionMesh region;
  region.points.resize(mesh.vertexCount());
  for (int v = 0; v < mesh.vertexCount(); ++v) region.points[v] = mesh.vertex(v);
  region.triangles.resize(mesh.triangleCount());
  for (int t = 0; t < mesh.triangleCount(); ++t) region.triangles[t] = mesh.triangles().col(t);
  region.marked.assign(region.triangles.size(), 0);
  for (const int t : marked) region.marked[t] = 1;
  return region;
}

TriangleMesh meshOf(const RegionMesh& region) {
  Eigen::Matrix3Xd p(3, region.points.size());
  for (size_t v = 0; v < region.points.size(); ++v) p.col(v) = region.points[v];
  Eigen::Matrix3Xi t(3, region.triangles.size());
  for (size_t k = 0; k < region.triangles.size(); ++k) t.col(k) = region.triangles[k];
  return TriangleMesh(std::move(p), std::move(t));
}

}  // namespace palpa::core
