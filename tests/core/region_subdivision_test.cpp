#include "palpa/core/region_subdivision.h"

#include <gtest/gtest.h>

#include "palpa/core/procedural_shapes.h"

namespace palpa::core {
namespace {

// Marks the triangles of the cube's top face (z = +50).
void markTopFace(RegionMesh& s) {
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    bool top = true;
    for (int c = 0; c < 3; ++c) top = top && s.points[s.triangles[t][c]].z() > 49.0;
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
  RegionMesh s = regionMeshOf(cube);
  // Mark the two triangles of the top face (z = +50).
  markTopFace(s);
  const SubdivisionReport report =
      subdivideRegion(s.points, s.triangles, s.marked, 12.5, cube.bounds());
  const TriangleMesh out = meshOf(s);
  EXPECT_GT(report.splitEdges, 0);
  EXPECT_EQ(out.triangleCount(), cube.triangleCount() + report.addedTriangles);
  EXPECT_TRUE(out.isClosed());
  EXPECT_NEAR(out.surfaceArea(), 6e4, 1e-6);
  EXPECT_NEAR(signedVolume(out), 1e6, 1e-3);  // orientation kept: still 100^3 outward
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    if (!s.marked[t]) continue;
    for (int c = 0; c < 3; ++c) {
      EXPECT_LE((s.points[s.triangles[t][c]] - s.points[s.triangles[t][(c + 1) % 3]]).norm(),
                12.5 + 1e-9);
    }
  }
  // The bottom face shares no edge with the top: it is left as it was.
  int bottom = 0;
  for (const Eigen::Vector3i& tri : s.triangles) {
    bool all = true;
    for (int c = 0; c < 3; ++c) all = all && s.points[tri[c]].z() < -49.0;
    bottom += all;
  }
  EXPECT_EQ(bottom, 2);
}

TEST(RegionSubdivision, OnlyTheRegionIsRefined) {
  // A 100 mm top face, a 20 mm region at its centre: refinement stays near the region.
  const TriangleMesh cube = makeCube(100.0, 1);
  RegionMesh s = regionMeshOf(cube);
  markTopFace(s);
  const Eigen::AlignedBox3d region(Eigen::Vector3d(-10, -10, 40), Eigen::Vector3d(10, 10, 60));
  subdivideRegion(s.points, s.triangles, s.marked, 2.5, region);
  const TriangleMesh out = meshOf(s);
  EXPECT_TRUE(out.isClosed());
  int inside = 0, far = 0;
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const Eigen::Vector3d c =
        (s.points[s.triangles[t][0]] + s.points[s.triangles[t][1]] + s.points[s.triangles[t][2]]) /
        3.0;
    if (region.contains(c)) ++inside;
    if (c.z() > 49.0 && c.head<2>().norm() > 45.0) ++far;
  }
  // The region's 400 mm^2 at edges <= 2.5 mm needs over 100 triangles...
  EXPECT_GT(inside, 100);
  // ...while refining the whole 1e4 mm^2 face that finely would take over 3000.
  EXPECT_LT(static_cast<int>(s.triangles.size()), 2000);
  EXPECT_LT(far, 40);
}

TEST(RegionSubdivision, FineMeshesAreLeftAlone) {
  const TriangleMesh sphere = makeSphere(45.0, 24);
  RegionMesh s = regionMeshOf(sphere);
  std::fill(s.marked.begin(), s.marked.end(), 1);
  const SubdivisionReport report =
      subdivideRegion(s.points, s.triangles, s.marked, 10.0, sphere.bounds());
  EXPECT_EQ(report.splitEdges, 0);
  EXPECT_EQ(s.triangles.size(), static_cast<size_t>(sphere.triangleCount()));
}

}  // namespace
}  // namespace palpa::core
