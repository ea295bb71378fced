#include "palpa/core/procedural_shapes.h"

#include <array>
#include <map>
#include <stdexcept>
#include <tuple>

namespace palpa::core {
namespace {

// The surface of the cube [-1, 1]^3 with each face cut into n x n quads (two triangles each),
// CCW seen from outside, with vertices on shared edges welded.
TriangleMesh unitCubeSurface(int n) {
  if (n < 1) throw std::invalid_argument("shape resolution must be at least 1");
  // Each face: normal axis, sign, and two tangent axes chosen so that u x v = sign * normal.
  struct Face {
    int axis;
    double sign;
    int u, v;
  };
  const std::array<Face, 6> faces{
      {{0, 1, 1, 2}, {0, -1, 2, 1}, {1, 1, 2, 0}, {1, -1, 0, 2}, {2, 1, 0, 1}, {2, -1, 1, 0}}};
  std::map<std::tuple<int, int, int>, int> index;  // integer lattice coordinate -> vertex
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3i> tris;
  auto vertexAt = [&](const Face& f, int i, int j) {
    std::array<int, 3> key{};
    key[f.axis] = f.sign > 0 ? n : -n;
    key[f.u] = 2 * i - n;
    key[f.v] = 2 * j - n;
    const auto [it, added] =
        index.try_emplace({key[0], key[1], key[2]}, static_cast<int>(points.size()));
    if (added) points.emplace_back(key[0], key[1], key[2]);
    return it->second;
  };
  for (const Face& f : faces) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const int a = vertexAt(f, i, j);
        const int b = vertexAt(f, i + 1, j);
        const int c = vertexAt(f, i + 1, j + 1);
        const int d = vertexAt(f, i, j + 1);
        tris.emplace_back(a, b, c);
        tris.emplace_back(a, c, d);
      }
    }
  }
  Eigen::Matrix3Xd positions(3, points.size());
  for (size_t k = 0; k < points.size(); ++k) positions.col(k) = points[k] / n;
  Eigen::Matrix3Xi triangles(3, tris.size());
  for (size_t k = 0; k < tris.size(); ++k) triangles.col(k) = tris[k];
  return TriangleMesh(std::move(positions), std::move(triangles));
}

}  // namespace

TriangleMesh makeCube(double edge_mm, int resolution) {
  const TriangleMesh unit = unitCubeSurface(resolution);
  return TriangleMesh(unit.positions() * (0.5 * edge_mm), unit.triangles());
}

TriangleMesh makeSphere(double radius_mm, int resolution) {
  // Project the cube onto the sphere through the tangent map x -> tan(pi/4 x), which evens
  // out the triangle sizes compared with a plain normalisation.
  const TriangleMesh unit = unitCubeSurface(resolution);
  Eigen::Matrix3Xd positions = unit.positions();
  for (Eigen::Index k = 0; k < positions.cols(); ++k) {
    Eigen::Vector3d p = positions.col(k);
    for (int c = 0; c < 3; ++c) {
      if (std::abs(p[c]) < 1.0) p[c] = std::tan(0.25 * M_PI * p[c]);
    }
    positions.col(k) = radius_mm * p.normalized();
  }
  return TriangleMesh(std::move(positions), unit.triangles());
}

}  // namespace palpa::core
