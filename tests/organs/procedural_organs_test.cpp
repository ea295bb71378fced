// The built-in organ shapes: watertight, outward, genus 0, one piece, at an adult's size, and
// graspable, at their catalog voxel; convergent and deterministic in the voxel.
#include "palpa/organs/procedural_organs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "palpa/core/grasp.h"
#include "palpa/core/mesh_bvh.h"

namespace palpa {
namespace {

// What the catalog promises for one organ: the bounding box [mm] and the volume [mm^3].
struct Expected {
  std::string name;
  Eigen::Vector3d extents;  // x (right to left), y (caudal to cranial), z (back to front)
  double minVolume;
  double maxVolume;
};

// Adult sizes (Gray's Anatomy / standard ultrasound sizes). Liver: 200 x 150 x 100 mm,
// 1.2-2.0 l. Kidney: 60 x 110 x 35 mm, 100-200 ml. Gallbladder: 90 mm long, 35 mm across at
// the fundus, 30-60 ml. Stomach: 250 mm tall and 100 mm wide with the J's hook, a solid tube
// 62 mm across at most (fundus and body), so 62 mm thick. Its volume, as pi r^2 along the
// centreline (130 mm of fundus and body at r = 30 mm, 70 mm of lower body at 24 mm, 60 mm of
// hook at 15 mm) plus the fundus's dome (2/3 pi 30^3), is about 0.59 l: so 0.5-0.8 l.
const std::vector<Expected>& expectedShapes() {
  static const std::vector<Expected> shapes{
      {"liver", {200.0, 150.0, 100.0}, 1.2e6, 2.0e6},
      {"kidney", {60.0, 110.0, 35.0}, 100e3, 200e3},
      {"gallbladder", {90.0, 35.0, 35.0}, 30e3, 60e3},
      {"stomach", {100.0, 250.0, 62.0}, 0.5e6, 0.8e6},
  };
  return shapes;
}

double defaultVoxel(const std::string& name) {
  int count = 0;
  const organs::OrganShapeInfo* infos = organs::organShapes(&count);
  for (int i = 0; i < count; ++i) {
    if (name == infos[i].name) return infos[i].defaultVoxel_mm;
  }
  ADD_FAILURE() << "no shape " << name;
  return 1.0;
}

double smallestArea(const core::TriangleMesh& mesh) {
  double smallest = std::numeric_limits<double>::infinity();
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const Eigen::Vector3d a = mesh.corner(t, 0);
    const Eigen::Vector3d b = mesh.corner(t, 1);
    const Eigen::Vector3d c = mesh.corner(t, 2);
    smallest = std::min(smallest, 0.5 * (b - a).cross(c - a).norm());
  }
  return smallest;
}

struct Topology {
  int edges = 0;
  int badEdges = 0;  // not used once in each direction by exactly two triangles
  int components = 0;
  int repeatedCorners = 0;
  int unusedVertices = 0;
};

Topology topologyOf(const core::TriangleMesh& mesh) {
  Topology out;
  // Per undirected edge: how often it is walked low -> high and high -> low.
  std::map<std::pair<int, int>, std::pair<int, int>> uses;
  std::vector<int> parent(mesh.vertexCount());
  std::iota(parent.begin(), parent.end(), 0);
  const auto root = [&parent](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  std::vector<bool> used(mesh.vertexCount(), false);
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.triangles()(c, t);
      const int b = mesh.triangles()((c + 1) % 3, t);
      used[a] = true;
      if (a == b) ++out.repeatedCorners;
      std::pair<int, int>& count = uses[{std::min(a, b), std::max(a, b)}];
      (a < b ? count.first : count.second) += 1;
      parent[root(a)] = root(b);
    }
  }
  out.edges = static_cast<int>(uses.size());
  for (const auto& [edge, count] : uses) {
    if (count.first != 1 || count.second != 1) ++out.badEdges;
  }
  for (int v = 0; v < mesh.vertexCount(); ++v) {
    if (!used[v]) ++out.unusedVertices;
    if (used[v] && root(v) == v) ++out.components;
  }
  return out;
}

TEST(ProceduralOrgans, CatalogListsTheFourShapesInOrder) {
  int count = 0;
  const organs::OrganShapeInfo* infos = organs::organShapes(&count);
  ASSERT_EQ(count, 4);
  const std::array<std::string, 4> names{"liver", "kidney", "gallbladder", "stomach"};
  for (int i = 0; i < count; ++i) {
    EXPECT_EQ(infos[i].name, names[i]);
    EXPECT_GT(std::string(infos[i].description).size(), 10u);
    EXPECT_GT(infos[i].defaultVoxel_mm, 0.2);
    EXPECT_LE(infos[i].defaultVoxel_mm, 50.0);
  }
}

TEST(ProceduralOrgans, EveryShapeIsAClosedOutwardGenusZeroSurfaceOfAdultSize) {
  for (const Expected& expected : expectedShapes()) {
    SCOPED_TRACE(expected.name);
    const double voxel = defaultVoxel(expected.name);
    const auto start = std::chrono::steady_clock::now();
    const core::TriangleMesh mesh = organs::makeOrganShape(expected.name, voxel);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const Topology topology = topologyOf(mesh);
    const double volume = mesh.signedVolume();
    const Eigen::Vector3d extents = mesh.bounds().sizes();
    std::printf(
        "%-12s voxel %.2f mm: %d triangles, %d vertices, %.1f ml, %.1f x %.1f x %.1f mm, "
        "smallest triangle %.3g mm^2, %.0f ms\n",
        expected.name.c_str(), voxel, mesh.triangleCount(), mesh.vertexCount(), volume / 1e3,
        extents.x(), extents.y(), extents.z(), smallestArea(mesh), ms);

    EXPECT_TRUE(mesh.isClosed());
    EXPECT_EQ(topology.badEdges, 0);  // manifold and consistently oriented
    EXPECT_EQ(topology.repeatedCorners, 0);
    EXPECT_EQ(topology.unusedVertices, 0);
    EXPECT_EQ(topology.components, 1);
    EXPECT_EQ(mesh.vertexCount() - topology.edges + mesh.triangleCount(), 2);  // genus 0
    EXPECT_GT(volume, expected.minVolume);  // positive: the triangles face outward
    EXPECT_LT(volume, expected.maxVolume);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(extents[k], expected.extents[k], 0.15 * expected.extents[k]) << "axis " << k;
    }
    EXPECT_LT(mesh.bounds().center().norm(), 1e-6);  // centred on the origin
    // Not merely nonzero: the smoothing leaves no slivers, which would upset the normals and
    // the region walk's separating-axis tests (measured: 0.09 voxel^2 at least).
    EXPECT_GT(smallestArea(mesh), 0.01 * voxel * voxel);
    EXPECT_GE(mesh.triangleCount(), 3000);
    EXPECT_LE(mesh.triangleCount(), 12000);
  }
}

TEST(ProceduralOrgans, ShapesHaveTheirAnatomicalFeatures) {
  // Liver: the right lobe (-x) is the thick one, the left lobe thins toward its tip.
  {
    const core::TriangleMesh liver = organs::makeOrganShape("liver", defaultVoxel("liver"));
    const double xMin = liver.bounds().min().x();
    const double xMax = liver.bounds().max().x();
    Eigen::AlignedBox3d right;
    Eigen::AlignedBox3d leftTip;
    for (int v = 0; v < liver.vertexCount(); ++v) {
      const Eigen::Vector3d p = liver.vertex(v);
      if (p.x() < xMin + 80.0) right.extend(p);
      if (p.x() > xMax - 30.0) leftTip.extend(p);
    }
    EXPECT_GT(right.sizes().z(), 90.0);
    EXPECT_LT(leftTip.sizes().z(), 0.5 * right.sizes().z());
    // The visceral face looks down and back: the liver ends higher behind than in front.
    double lowestFront = 1e9;
    double lowestBack = 1e9;
    for (int v = 0; v < liver.vertexCount(); ++v) {
      const Eigen::Vector3d p = liver.vertex(v);
      if (p.z() > 20.0) lowestFront = std::min(lowestFront, p.y());
      if (p.z() < -20.0) lowestBack = std::min(lowestBack, p.y());
    }
    EXPECT_GT(lowestBack, lowestFront + 5.0);
    // The landmarks, as the surface's height over columns of the mesh (centred on its box,
    // mm): the extreme z, or y, of the vertices within 2.5 mm of a vertical (or horizontal)
    // line, against the mean of its two neighbours 6 to 22 mm away on either side.
    // NaN where no vertex is near the line, which fails any comparison.
    auto extreme = [&liver](double x, double y, double z0, double z1, int axis, bool lowest) {
      double best = std::numeric_limits<double>::quiet_NaN();
      for (int v = 0; v < liver.vertexCount(); ++v) {
        const Eigen::Vector3d p = liver.vertex(v);
        if (std::abs(p.x() - x) >= 2.5) continue;
        if (axis == 2 ? std::abs(p.y() - y) >= 2.5 : p.z() < z0 || p.z() > z1) continue;
        if (std::isnan(best) || (lowest ? p[axis] < best : p[axis] > best)) best = p[axis];
      }
      return best;
    };
    auto top = [&](double x, double y) { return extreme(x, y, 0.0, 0.0, 2, false); };
    auto bottom = [&](double x, double y) { return extreme(x, y, 0.0, 0.0, 2, true); };
    auto front = [&](double x) { return extreme(x, 0.0, 25.0, 45.0, 1, true); };
    // The falciform ligament's line: a groove over the anterior face between the lobes.
    for (const double y : {-10.0, 10.0}) {
      EXPECT_LT(top(6.0, y), 0.5 * (top(0.0, y) + top(12.0, y)) - 4.0) << "y " << y;
    }
    // The umbilical notch: the inferior border set back where the groove meets it.
    EXPECT_GT(front(6.0), 0.5 * (front(0.0) + front(12.0)) + 3.0);
    // The gallbladder fossa: the underside of the right lobe hollowed near the border.
    EXPECT_GT(bottom(-14.0, -41.0), 0.5 * (bottom(-34.0, -41.0) + bottom(6.0, -41.0)) + 5.0);
    // The caudate lobe: it stands out of the underside behind the fossa.
    EXPECT_LT(bottom(-2.0, 35.0), 0.5 * (bottom(-24.0, 35.0) + bottom(20.0, 35.0)) - 3.0);
  }
  // Kidney: the hilum notches the medial (+x) border at mid-height.
  {
    const core::TriangleMesh kidney = organs::makeOrganShape("kidney", defaultVoxel("kidney"));
    double medialAtHilum = -1e9;
    double medialAtPoles = -1e9;
    for (int v = 0; v < kidney.vertexCount(); ++v) {
      const Eigen::Vector3d p = kidney.vertex(v);
      if (std::abs(p.y()) < 5.0) medialAtHilum = std::max(medialAtHilum, p.x());
      if (std::abs(std::abs(p.y()) - 30.0) < 5.0) medialAtPoles = std::max(medialAtPoles, p.x());
    }
    EXPECT_LT(medialAtHilum, medialAtPoles - 3.0);
  }
  // Gallbladder: 35 mm across at the fundus (-x), tapering to a neck of about 12 mm (+x).
  {
    const core::TriangleMesh gb =
        organs::makeOrganShape("gallbladder", defaultVoxel("gallbladder"));
    const double xMin = gb.bounds().min().x();
    const double xMax = gb.bounds().max().x();
    Eigen::AlignedBox3d fundus;
    Eigen::AlignedBox3d neck;
    for (int v = 0; v < gb.vertexCount(); ++v) {
      const Eigen::Vector3d p = gb.vertex(v);
      if (std::abs(p.x() - (xMin + 17.5)) < 2.0) fundus.extend(p);
      if (std::abs(p.x() - (xMax - 6.0)) < 1.0) neck.extend(p);
    }
    EXPECT_NEAR(fundus.sizes().z(), 35.0, 3.0);
    EXPECT_NEAR(neck.sizes().z(), 12.0, 2.0);
    // Hartmann's pouch bulges below (-y) the infundibulum, 19 mm from the neck's end.
    auto lowest = [&gb](double x) {  // NaN where no vertex is near x
      double y = std::numeric_limits<double>::quiet_NaN();
      for (int v = 0; v < gb.vertexCount(); ++v) {
        if (std::abs(gb.vertex(v).x() - x) >= 1.5) continue;
        if (std::isnan(y) || gb.vertex(v).y() < y) y = gb.vertex(v).y();
      }
      return y;
    };
    EXPECT_LT(lowest(xMax - 19.0), 0.5 * (lowest(xMax - 33.0) + lowest(xMax - 7.0)) - 2.5);
  }
  // Stomach: a J, its lowest part lies right of the fundus and the hook's end rises again.
  {
    const core::TriangleMesh stomach = organs::makeOrganShape("stomach", defaultVoxel("stomach"));
    const Eigen::AlignedBox3d box = stomach.bounds();
    Eigen::Vector3d top = Eigen::Vector3d::Zero();
    Eigen::Vector3d bottom = Eigen::Vector3d::Zero();
    int topCount = 0;
    int bottomCount = 0;
    double yAtRightEnd = 0.0;
    double xRightmost = -1e9;
    for (int v = 0; v < stomach.vertexCount(); ++v) {
      const Eigen::Vector3d p = stomach.vertex(v);
      if (p.y() > box.max().y() - 40.0) top += p, ++topCount;
      if (p.y() < box.min().y() + 20.0) bottom += p, ++bottomCount;
      if (p.x() > xRightmost) xRightmost = p.x(), yAtRightEnd = p.y();
    }
    top /= topCount;
    bottom /= bottomCount;
    EXPECT_GT(bottom.x() - top.x(), 15.0);
    EXPECT_GT(yAtRightEnd, box.min().y() + 20.0);
    // The pyloric sphincter: a waist in the rising hook (x > 25 mm), thinner than the antrum
    // below it and the duodenal bulb above.
    auto thickness = [&](double y) {  // NaN where no vertex is near y
      double lo = 1e9, hi = -1e9;
      int count = 0;
      for (int v = 0; v < stomach.vertexCount(); ++v) {
        const Eigen::Vector3d p = stomach.vertex(v);
        if (p.x() <= 25.0 || std::abs(p.y() - y) >= 1.5) continue;
        lo = std::min(lo, p.z());
        hi = std::max(hi, p.z());
        ++count;
      }
      return count > 1 ? hi - lo : std::numeric_limits<double>::quiet_NaN();
    };
    const double pylorus = box.min().y() + 53.5;
    EXPECT_LT(thickness(pylorus),
              std::min(thickness(pylorus - 14.0), thickness(pylorus + 10.0)) - 4.0);
  }
}

TEST(ProceduralOrgans, HalvingTheVoxelQuadruplesTrianglesAndKeepsTheVolume) {
  for (const Expected& expected : expectedShapes()) {
    SCOPED_TRACE(expected.name);
    const double voxel = defaultVoxel(expected.name);
    const core::TriangleMesh coarse = organs::makeOrganShape(expected.name, voxel);
    const core::TriangleMesh fine = organs::makeOrganShape(expected.name, 0.5 * voxel);
    const double ratio = static_cast<double>(fine.triangleCount()) / coarse.triangleCount();
    const double coarseVolume = coarse.signedVolume();
    const double fineVolume = fine.signedVolume();
    std::printf("%-12s %d -> %d triangles (x%.2f), %.2f -> %.2f ml (%+.2f%%)\n",
                expected.name.c_str(), coarse.triangleCount(), fine.triangleCount(), ratio,
                coarseVolume / 1e3, fineVolume / 1e3,
                100.0 * (coarseVolume - fineVolume) / fineVolume);
    EXPECT_GT(ratio, 3.0);
    EXPECT_LT(ratio, 5.0);
    EXPECT_LT(std::abs(coarseVolume - fineVolume), 0.03 * fineVolume);
    EXPECT_TRUE(fine.isClosed());
  }
}

TEST(ProceduralOrgans, EvenTheCoarsestVoxelGivesAClosedOutwardMesh) {
  for (const Expected& expected : expectedShapes()) {
    SCOPED_TRACE(expected.name);
    for (const double voxel : {12.0, 50.0}) {
      const core::TriangleMesh mesh = organs::makeOrganShape(expected.name, voxel);
      const Topology topology = topologyOf(mesh);
      EXPECT_GT(mesh.triangleCount(), 0) << voxel;
      EXPECT_TRUE(mesh.isClosed()) << voxel;
      EXPECT_EQ(topology.badEdges, 0) << voxel;
      EXPECT_GT(mesh.signedVolume(), 0.0) << voxel;
    }
  }
}

TEST(ProceduralOrgans, BadInputThrows) {
  EXPECT_THROW(organs::makeOrganShape("spleen", 4.0), std::invalid_argument);
  EXPECT_THROW(organs::makeOrganShape("", 4.0), std::invalid_argument);
  EXPECT_THROW(organs::makeOrganShape("Liver", 4.0), std::invalid_argument);  // names are exact
  EXPECT_THROW(organs::makeOrganShape("liver", 0.0), std::invalid_argument);
  EXPECT_THROW(organs::makeOrganShape("liver", 0.2), std::invalid_argument);
  EXPECT_THROW(organs::makeOrganShape("liver", -4.0), std::invalid_argument);
  EXPECT_THROW(organs::makeOrganShape("liver", 50.01), std::invalid_argument);
  EXPECT_THROW(organs::makeOrganShape("liver", std::nan("")), std::invalid_argument);
  EXPECT_THROW(organs::makeOrganShape("liver", std::numeric_limits<double>::infinity()),
               std::invalid_argument);
  EXPECT_NO_THROW(organs::makeOrganShape("kidney", 50.0));
}

TEST(ProceduralOrgans, SameInputGivesTheSameMesh) {
  for (const Expected& expected : expectedShapes()) {
    SCOPED_TRACE(expected.name);
    const core::TriangleMesh a = organs::makeOrganShape(expected.name, 5.0);
    const core::TriangleMesh b = organs::makeOrganShape(expected.name, 5.0);
    ASSERT_EQ(a.vertexCount(), b.vertexCount());
    ASSERT_EQ(a.triangleCount(), b.triangleCount());
    EXPECT_TRUE(a.positions() == b.positions());  // bit for bit
    EXPECT_TRUE(a.triangles() == b.triangles());
  }
}

// The grasp on each shape: taken 1 mm above the highest (most anterior, +z) point and pulled
// 10 mm outward over 500 ticks, the tissue pulls the hand back toward the organ.
TEST(ProceduralOrgans, GraspOnTheTopPullsBack) {
  for (const Expected& expected : expectedShapes()) {
    SCOPED_TRACE(expected.name);
    const core::TriangleMesh mesh =
        organs::makeOrganShape(expected.name, defaultVoxel(expected.name));
    const core::MeshBvh bvh(mesh);
    core::Grasp grasp(bvh, core::GraspSettings{});
    Eigen::Vector3d probe = mesh.bounds().center();
    // So far above that the closest point is the highest one: at height H, a point d to the
    // side costs d^2 / 2H in distance, so 10 m puts it within 1 mm of the top.
    probe.z() = mesh.bounds().max().z() + 10000.0;
    const core::ClosestPoint top = bvh.closestPoint(probe);
    EXPECT_GT(top.point.z(), mesh.bounds().max().z() - 0.1);
    core::Pose tip;
    tip.position = top.point + Eigen::Vector3d::UnitZ();
    const core::GraspStart start = grasp.begin(tip);
    ASSERT_EQ(start.status, core::GraspStatus::Started);
    EXPECT_NEAR(start.distance_mm, 1.0, 0.05);
    core::Wrench wrench;
    for (int tick = 1; tick <= 500; ++tick) {
      core::Pose p = tip;
      p.position.z() += 10.0 * tick / 500.0;
      wrench = grasp.step(p);
    }
    std::printf("%-12s grasp force after a 10 mm pull: (%.2f, %.2f, %.2f) mN\n",
                expected.name.c_str(), wrench.force.x(), wrench.force.y(), wrench.force.z());
    EXPECT_TRUE(wrench.force.allFinite());
    EXPECT_LT(wrench.force.z(), -1.0);  // down, toward the organ, more than 1 mN
    EXPECT_GT(-wrench.force.z(), 0.8 * wrench.force.norm());  // and mostly along the pull
  }
}

}  // namespace
}  // namespace palpa
