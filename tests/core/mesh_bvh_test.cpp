#include "palpa/core/mesh_bvh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "palpa/core/geometry_kernels.h"
#include "palpa/core/procedural_shapes.h"

namespace palpa::core {
namespace {

using Eigen::Vector3d;

// The fast winding number's documented accuracy (mesh_bvh.h): its dipole far field is within
// a few 1e-2 of the exact sum on closed meshes and up to about 1e-1 near an open rim. A sign
// or scale error in the far field would be off by O(1).
constexpr double kFastClosed = 5e-2;
constexpr double kFastOpen = 1e-1;

Vector3d randomPoint(std::mt19937& rng, const Eigen::AlignedBox3d& box) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  return box.min() + Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(box.sizes());
}

Eigen::AlignedBox3d grown(const Eigen::AlignedBox3d& box, double factor) {
  const Vector3d half = 0.5 * factor * box.sizes();
  return {box.center() - half, box.center() + half};
}

// The brute-force answers: loops over every triangle or vertex.
double bruteForceDistance(const TriangleMesh& mesh, const Vector3d& q) {
  double best = std::numeric_limits<double>::infinity();
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const Vector3d p =
        closestPointOnTriangle(q, mesh.corner(t, 0), mesh.corner(t, 1), mesh.corner(t, 2));
    best = std::min(best, (p - q).norm());
  }
  return best;
}

double bruteForceVertexSquaredDistance(const TriangleMesh& mesh, const Vector3d& q) {
  double best = std::numeric_limits<double>::infinity();
  for (int v = 0; v < mesh.vertexCount(); ++v) {
    best = std::min(best, (mesh.vertex(v) - q).squaredNorm());
  }
  return best;
}

std::vector<int> bruteForceInBox(const TriangleMesh& mesh, const Eigen::AlignedBox3d& box) {
  std::vector<int> out;
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    if (triangleBoxOverlap(box.center(), 0.5 * box.sizes(), mesh.corner(t, 0), mesh.corner(t, 1),
                           mesh.corner(t, 2))) {
      out.push_back(t);
    }
  }
  return out;
}

// A bumpy closed surface (a sphere with radius varying by +-30 %), so that the tree is not
// built over a perfectly symmetric shape.
TriangleMesh blob() {
  const TriangleMesh sphere = makeSphere(40.0, 12);
  Eigen::Matrix3Xd p = sphere.positions();
  for (Eigen::Index k = 0; k < p.cols(); ++k) {
    const Vector3d x = p.col(k) / 40.0;
    p.col(k) *= 1.0 + 0.3 * std::sin(3 * x.x()) * std::cos(2 * x.y() + x.z());
  }
  return TriangleMesh(p, sphere.triangles());
}

TriangleMesh reversed(const TriangleMesh& mesh) {
  Eigen::Matrix3Xi t = mesh.triangles();
  t.row(1).swap(t.row(2));
  return TriangleMesh(mesh.positions(), t);
}

// Two meshes as one: the second's vertex indices shifted past the first's.
TriangleMesh merged(const TriangleMesh& a, const TriangleMesh& b) {
  Eigen::Matrix3Xd p(3, a.vertexCount() + b.vertexCount());
  p << a.positions(), b.positions();
  Eigen::Matrix3Xi t(3, a.triangleCount() + b.triangleCount());
  t << a.triangles(), (b.triangles().array() + a.vertexCount()).matrix();
  return TriangleMesh(p, t);
}

void expectClosestPointMatchesBruteForce(const TriangleMesh& mesh, int queries, unsigned seed) {
  const MeshBvh bvh(mesh);
  std::mt19937 rng(seed);
  const Eigen::AlignedBox3d box = grown(mesh.bounds(), 1.6);
  for (int i = 0; i < queries; ++i) {
    const Vector3d q = randomPoint(rng, box);
    const ClosestPoint c = bvh.closestPoint(q);
    ASSERT_GE(c.triangle, 0);
    ASSERT_LT(c.triangle, mesh.triangleCount());
    EXPECT_NEAR(c.distance, bruteForceDistance(mesh, q), 1e-12) << "query " << q.transpose();
    EXPECT_NEAR((c.point - q).norm(), c.distance, 1e-12);
    // The point lies on the triangle reported.
    const Vector3d onTriangle =
        closestPointOnTriangle(c.point, mesh.corner(c.triangle, 0), mesh.corner(c.triangle, 1),
                               mesh.corner(c.triangle, 2));
    EXPECT_LT((onTriangle - c.point).norm(), 1e-9);
  }
}

TEST(MeshBvh, ClosestPointMatchesBruteForce) {
  expectClosestPointMatchesBruteForce(makeSphere(45.0, 10), 500, 1);
  expectClosestPointMatchesBruteForce(makeCube(100.0, 7), 500, 2);
  expectClosestPointMatchesBruteForce(blob(), 500, 3);
}

TEST(MeshBvh, ClosestPointOnTheSurfaceIsAtZeroDistance) {
  const TriangleMesh cube = makeCube(100.0, 5);
  const MeshBvh bvh(cube);
  // Points on the faces and an inside point whose nearest face is known: z = 50 at 8 mm.
  EXPECT_NEAR(bvh.closestPoint(Vector3d(13, -7, 50)).distance, 0.0, 1e-12);
  EXPECT_NEAR(bvh.closestPoint(Vector3d(-50, 21, 3)).distance, 0.0, 1e-12);
  const ClosestPoint inner = bvh.closestPoint(Vector3d(5, 10, 42));
  EXPECT_NEAR(inner.distance, 8.0, 1e-12);
  EXPECT_LT((inner.point - Vector3d(5, 10, 50)).norm(), 1e-12);
  // Outside beyond a corner the answer is the corner itself.
  const ClosestPoint corner = bvh.closestPoint(Vector3d(60, 70, -80));
  EXPECT_LT((corner.point - Vector3d(50, 50, -50)).norm(), 1e-12);
  EXPECT_NEAR(corner.distance, std::sqrt(100.0 + 400.0 + 900.0), 1e-12);
}

TEST(MeshBvh, NearestVertexMatchesBruteForce) {
  for (const TriangleMesh& mesh : {makeSphere(45.0, 10), makeCube(100.0, 7), blob()}) {
    const MeshBvh bvh(mesh);
    std::mt19937 rng(11);
    const Eigen::AlignedBox3d box = grown(mesh.bounds(), 1.6);
    for (int i = 0; i < 500; ++i) {
      const Vector3d q = randomPoint(rng, box);
      const int v = bvh.nearestVertex(q);
      ASSERT_GE(v, 0);
      ASSERT_LT(v, mesh.vertexCount());
      // Compare distances, not indices, so that an exact tie may go either way.
      EXPECT_EQ((mesh.vertex(v) - q).squaredNorm(), bruteForceVertexSquaredDistance(mesh, q))
          << "query " << q.transpose();
    }
  }
}

TEST(MeshBvh, NearestVertexOfAVertexIsItself) {
  const TriangleMesh sphere = makeSphere(45.0, 8);
  const MeshBvh bvh(sphere);
  for (int v = 0; v < sphere.vertexCount(); v += 7) {
    EXPECT_EQ(bvh.nearestVertex(sphere.vertex(v)), v);
  }
}

TEST(MeshBvh, TrianglesInBoxMatchesBruteForce) {
  for (const TriangleMesh& mesh : {makeSphere(45.0, 10), makeCube(100.0, 7), blob()}) {
    const MeshBvh bvh(mesh);
    std::mt19937 rng(5);
    const Eigen::AlignedBox3d bounds = grown(mesh.bounds(), 1.4);
    std::uniform_real_distribution<double> size(0.5, 60.0);
    int nonEmpty = 0;
    for (int i = 0; i < 400; ++i) {
      const Vector3d lo = randomPoint(rng, bounds);
      const Eigen::AlignedBox3d box(lo, lo + Vector3d(size(rng), size(rng), size(rng)));
      std::vector<int> found;
      bvh.trianglesInBox(box, found);
      std::sort(found.begin(), found.end());
      EXPECT_EQ(found, bruteForceInBox(mesh, box))
          << "box " << box.min().transpose() << " / " << box.max().transpose();
      nonEmpty += !found.empty();
    }
    // The comparison must have exercised many non-trivial boxes.
    EXPECT_GT(nonEmpty, 100);
  }
}

TEST(MeshBvh, TrianglesInBoxAppendsAndCoversWholeMesh) {
  const TriangleMesh cube = makeCube(100.0, 4);
  const MeshBvh bvh(cube);
  std::vector<int> out{-7};
  bvh.trianglesInBox(Eigen::AlignedBox3d(Vector3d::Constant(-60), Vector3d::Constant(60)), out);
  ASSERT_EQ(out.size(), 1u + cube.triangleCount());
  EXPECT_EQ(out.front(), -7);  // appended, not replaced
  std::sort(out.begin() + 1, out.end());
  for (int t = 0; t < cube.triangleCount(); ++t) EXPECT_EQ(out[1 + t], t);
  // A box strictly inside the cube touches no triangle; one touching the face z = 50 does.
  std::vector<int> inside;
  bvh.trianglesInBox(Eigen::AlignedBox3d(Vector3d::Constant(-40), Vector3d::Constant(40)), inside);
  EXPECT_TRUE(inside.empty());
  std::vector<int> touching;
  bvh.trianglesInBox(Eigen::AlignedBox3d(Vector3d(-1, -1, 40), Vector3d(1, 1, 50)), touching);
  EXPECT_FALSE(touching.empty());
}

// Winding numbers at random points against inside/outside decided by geometry alone:
// `size` is the point's radius for a sphere or its max-norm for a cube, compared with the
// shape's `radius` (half-edge for the cube), skipping a 1 mm band around the surface, which
// covers the inscribed sphere polyhedron's deviation (< 0.3 mm at resolution 16).
template <class Size>
void expectWindingInsideOutside(const TriangleMesh& mesh, double radius, Size size) {
  const MeshBvh bvh(mesh);
  std::mt19937 rng(17);
  const Eigen::AlignedBox3d box = grown(mesh.bounds(), 2.0);
  int inside = 0;
  for (int i = 0; i < 400; ++i) {
    const Vector3d q = randomPoint(rng, box);
    const double s = size(q);
    if (std::abs(s - radius) < 1.0) continue;
    const double expected = s < radius ? 1.0 : 0.0;
    inside += s < radius;
    EXPECT_NEAR(bvh.windingNumberExact(q), expected, 1e-9) << q.transpose();
    EXPECT_NEAR(bvh.windingNumber(q), expected, kFastClosed) << q.transpose();
  }
  EXPECT_GT(inside, 20);
}

TEST(MeshBvh, WindingNumberIsOneInsideAndZeroOutsideClosedMeshes) {
  expectWindingInsideOutside(makeSphere(45.0, 16), 45.0,
                             [](const Vector3d& q) { return q.norm(); });
  expectWindingInsideOutside(makeCube(100.0, 6), 50.0,
                             [](const Vector3d& q) { return q.lpNorm<Eigen::Infinity>(); });
}

TEST(MeshBvh, WindingNumberCountsOrientationAndNesting) {
  const TriangleMesh outer = makeSphere(45.0, 12);
  const TriangleMesh inner = makeSphere(20.0, 8);
  // Reversed triangles wind the other way: -1 inside.
  const TriangleMesh flipped = reversed(outer);
  const MeshBvh flippedBvh(flipped);
  EXPECT_NEAR(flippedBvh.windingNumberExact(Vector3d(3, -5, 10)), -1.0, 1e-9);
  EXPECT_NEAR(flippedBvh.windingNumber(Vector3d(3, -5, 10)), -1.0, kFastClosed);
  // Two nested outward spheres: 2 inside both, 1 between them, 0 outside.
  const TriangleMesh nested = merged(outer, inner);
  const MeshBvh nestedBvh(nested);
  EXPECT_NEAR(nestedBvh.windingNumberExact(Vector3d(1, 2, 3)), 2.0, 1e-9);
  EXPECT_NEAR(nestedBvh.windingNumber(Vector3d(1, 2, 3)), 2.0, kFastClosed);
  EXPECT_NEAR(nestedBvh.windingNumberExact(Vector3d(0, 30, 0)), 1.0, 1e-9);
  EXPECT_NEAR(nestedBvh.windingNumber(Vector3d(0, 30, 0)), 1.0, kFastClosed);
  EXPECT_NEAR(nestedBvh.windingNumber(Vector3d(0, 80, 0)), 0.0, kFastClosed);
  // The inner sphere reversed makes a hollow shell: 0 in the cavity.
  const TriangleMesh shell = merged(outer, reversed(inner));
  const MeshBvh shellBvh(shell);  // the tree keeps a pointer: the mesh must outlive it
  EXPECT_NEAR(shellBvh.windingNumber(Vector3d(1, 2, 3)), 0.0, kFastClosed);
}

TEST(MeshBvh, WindingNumberOfCubeWithoutOneFace) {
  // With the face z = +50 removed, the centre sees the missing face's 4 pi / 6 as a hole:
  // w = 1 - 1/6. On the axis below the hole at z, the missing square of half-side 50 at
  // height h = 50 - z subtends 4 atan(50^2 / (h sqrt(h^2 + 2 50^2))).
  const TriangleMesh cube = makeCube(100.0, 6);
  std::vector<int> kept;
  for (int t = 0; t < cube.triangleCount(); ++t) {
    const double z = (cube.corner(t, 0) + cube.corner(t, 1) + cube.corner(t, 2)).z() / 3.0;
    if (z < 50.0 - 1e-9) kept.push_back(t);
  }
  Eigen::Matrix3Xi triangles(3, kept.size());
  for (size_t k = 0; k < kept.size(); ++k) triangles.col(k) = cube.triangles().col(kept[k]);
  const TriangleMesh open(cube.positions(), triangles);
  ASSERT_FALSE(open.isClosed());
  const MeshBvh bvh(open);
  for (const double z : {-40.0, -10.0, 0.0, 20.0, 45.0}) {
    const double h = 50.0 - z;
    const double hole = 4.0 * std::atan(2500.0 / (h * std::sqrt(h * h + 5000.0)));
    const double expected = 1.0 - hole / (4.0 * M_PI);
    EXPECT_NEAR(bvh.windingNumberExact(Vector3d(0, 0, z)), expected, 1e-9) << "z " << z;
    EXPECT_NEAR(bvh.windingNumber(Vector3d(0, 0, z)), expected, kFastOpen) << "z " << z;
  }
  EXPECT_NEAR(bvh.windingNumberExact(Vector3d::Zero()), 5.0 / 6.0, 1e-9);
}

TEST(MeshBvh, FastWindingNumberAgreesWithExactEverywhere) {
  // Including points very near the surface, where the far field must not be used.
  const TriangleMesh mesh = blob();
  const MeshBvh bvh(mesh);
  std::mt19937 rng(23);
  const Eigen::AlignedBox3d box = grown(mesh.bounds(), 1.5);
  double worst = 0.0;
  for (int i = 0; i < 300; ++i) {
    const Vector3d q = randomPoint(rng, box);
    worst = std::max(worst, std::abs(bvh.windingNumber(q) - bvh.windingNumberExact(q)));
    // Just off a random surface point, on both sides.
    const int t = i % mesh.triangleCount();
    const Vector3d c = (mesh.corner(t, 0) + mesh.corner(t, 1) + mesh.corner(t, 2)) / 3.0;
    const Vector3d n = (mesh.corner(t, 1) - mesh.corner(t, 0))
                           .cross(mesh.corner(t, 2) - mesh.corner(t, 0))
                           .normalized();
    for (const double offset : {-0.05, 0.05}) {
      const Vector3d p = c + offset * n;
      const double exact = bvh.windingNumberExact(p);
      EXPECT_NEAR(exact, offset < 0 ? 1.0 : 0.0, 1e-6) << "triangle " << t;
      worst = std::max(worst, std::abs(bvh.windingNumber(p) - exact));
    }
  }
  EXPECT_LT(worst, kFastClosed);
}

TEST(MeshBvh, EmptyMeshAnswersNothing) {
  const TriangleMesh empty;
  const MeshBvh bvh(empty);
  const ClosestPoint c = bvh.closestPoint(Vector3d(1, 2, 3));
  EXPECT_EQ(c.triangle, -1);
  EXPECT_TRUE(std::isinf(c.distance));
  EXPECT_EQ(bvh.nearestVertex(Vector3d(1, 2, 3)), -1);
  std::vector<int> out;
  bvh.trianglesInBox(Eigen::AlignedBox3d(Vector3d::Constant(-1), Vector3d::Constant(1)), out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(bvh.windingNumber(Vector3d::Zero()), 0.0);
  EXPECT_EQ(bvh.windingNumberExact(Vector3d::Zero()), 0.0);
}

TEST(MeshBvh, SingleTriangleMesh) {
  Eigen::Matrix3Xd p(3, 3);
  p << 0, 4, 0,  //
      0, 0, 4,   //
      0, 0, 0;
  Eigen::Matrix3Xi t(3, 1);
  t << 0, 1, 2;
  const TriangleMesh mesh(p, t);
  const MeshBvh bvh(mesh);
  const ClosestPoint c = bvh.closestPoint(Vector3d(1, 1, 3));
  EXPECT_EQ(c.triangle, 0);
  EXPECT_NEAR(c.distance, 3.0, 1e-12);
  EXPECT_EQ(bvh.nearestVertex(Vector3d(3.5, 0.2, 1)), 1);
}

}  // namespace
}  // namespace palpa::core
