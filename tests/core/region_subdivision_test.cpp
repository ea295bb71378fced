#include "palpa/core/region_subdivision.h"

#include <gtest/gtest.h>

#include "palpa/core/procedural_shapes.h"

namespace palpa::core {
namespace {

struct Soup {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3i> tris;
  std::vector<std::uint8_t> marked;
};

Soup soupOf(const TriangleMesh& mesh) {
  Soup s;
  for (int v = 0; v < mesh.vertexCount(); ++v) s.points.push_back(mesh.vertex(v));
  for (int t = 0; t < mesh.triangleCount(); ++t) s.tris.push_back(mesh.triangles().col(t));
  s.marked.assign(s.tris.size(), 0);
  return s;
}

TriangleMesh meshOf(const Soup& s) {
  Eigen::Matrix3Xd p(3, s.points.size());
  for (size_t v = 0; v < s.points.size(); ++v) p.col(v) = s.points[v];
  Eigen::Matrix3Xi t(3, s.tris.size());
  for (size_t k = 0; k < s.tris.size(); ++k) t.col(k) = s.tris[k];
  return TriangleMesh(p, t);
}

// Marks the triangles of the cube's top face (z = +50).
void markTopFace(Soup& s) {
  for (size_t t = 0; t < s.tris.size(); ++t) {
    bool top = true;
    for (int c = 0; c < 3; ++c) top = top && s.points[s.tris[t][c]].z() > 49.0;
    s.marked[t] = top;
  }
}

double signedVolume(const TriangleMesh& m) {
  double v = 0.0;
  for (int t = 0; t < m.triangleCount(); ++t)
    v += m.corner(t, 0).dot(m.corner(t, 1).cross(m.corner(t, 2))) / 6.0;
  return v;
}

TEST(RegionSubdivision, MarkedEdgesEndUpShortAndTheMeshStaysClosed) {
  // The cube with one quad per face: 12 triangles of 100 mm legs (the thin-box problem).
  const TriangleMesh cube = makeCube(100.0, 1);
  Soup s = soupOf(cube);
  // Mark the two triangles of the top face (z = +50).
  markTopFace(s);
  const SubdivisionReport report = subdivideRegion(s.points, s.tris, s.marked, 12.5, cube.bounds());
  const TriangleMesh out = meshOf(s);
  EXPECT_GT(report.splitEdges, 0);
  EXPECT_EQ(out.triangleCount(), cube.triangleCount() + report.addedTriangles);
  EXPECT_TRUE(out.isClosed());
  EXPECT_NEAR(out.surfaceArea(), 6e4, 1e-6);
  EXPECT_NEAR(signedVolume(out), 1e6, 1e-3);  // orientation kept: still 100^3 outward
  for (size_t t = 0; t < s.tris.size(); ++t) {
    if (!s.marked[t]) continue;
    for (int c = 0; c < 3; ++c) {
      EXPECT_LE((s.points[s.tris[t][c]] - s.points[s.tris[t][(c + 1) % 3]]).norm(), 12.5 + 1e-9);
    }
  }
  // The bottom face shares no edge with the top: it is left as it was.
  int bottom = 0;
  for (const Eigen::Vector3i& tri : s.tris) {
    bool all = true;
    for (int c = 0; c < 3; ++c) all = all && s.points[tri[c]].z() < -49.0;
    bottom += all;
  }
  EXPECT_EQ(bottom, 2);
}

TEST(RegionSubdivision, OnlyTheRegionIsRefined) {
  // A 100 mm top face, a 20 mm region at its centre: refinement stays near the region.
  const TriangleMesh cube = makeCube(100.0, 1);
  Soup s = soupOf(cube);
  markTopFace(s);
  const Eigen::AlignedBox3d region(Eigen::Vector3d(-10, -10, 40), Eigen::Vector3d(10, 10, 60));
  subdivideRegion(s.points, s.tris, s.marked, 2.5, region);
  const TriangleMesh out = meshOf(s);
  EXPECT_TRUE(out.isClosed());
  int inside = 0, far = 0;
  for (size_t t = 0; t < s.tris.size(); ++t) {
    const Eigen::Vector3d c =
        (s.points[s.tris[t][0]] + s.points[s.tris[t][1]] + s.points[s.tris[t][2]]) / 3.0;
    if (region.contains(c)) ++inside;
    if (c.z() > 49.0 && c.head<2>().norm() > 45.0) ++far;
  }
  // The region's 400 mm^2 at edges <= 2.5 mm needs over 100 triangles...
  EXPECT_GT(inside, 100);
  // ...while refining the whole 1e4 mm^2 face that finely would take over 3000.
  EXPECT_LT(static_cast<int>(s.tris.size()), 2000);
  EXPECT_LT(far, 40);
}

TEST(RegionSubdivision, FineMeshesAreLeftAlone) {
  const TriangleMesh sphere = makeSphere(45.0, 24);
  Soup s = soupOf(sphere);
  std::fill(s.marked.begin(), s.marked.end(), 1);
  const SubdivisionReport report =
      subdivideRegion(s.points, s.tris, s.marked, 10.0, sphere.bounds());
  EXPECT_EQ(report.splitEdges, 0);
  EXPECT_EQ(s.tris.size(), static_cast<size_t>(sphere.triangleCount()));
}

}  // namespace
}  // namespace palpa::core
