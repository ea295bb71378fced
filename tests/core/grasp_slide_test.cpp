// Grasp::slideGrip, the sliding probe's footprint embedded afresh (SurfaceBond::reembed), and
// the lattice built further along that takes over its shape (Grasp::takeDeformation), on the
// tissue model's sphere.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "alloc_counter.h"
#include "grasp_scenes.h"

namespace palpa::test {
namespace {

core::Pose lifted(const core::Pose& tip, const Eigen::Vector3d& d) {
  core::Pose p = tip;
  p.position += d;
  return p;
}

TEST(GraspSlide, AFootprintEmbeddedAfreshInPlaceIsTheSameBond) {
  TissueSphereScene scene;
  core::Grasp a(scene.bvh, scene.settings), b(scene.bvh, scene.settings);
  ASSERT_EQ(a.begin(scene.tip).status, core::GraspStatus::Started);
  ASSERT_EQ(b.begin(scene.tip).status, core::GraspStatus::Started);
  ASSERT_TRUE(b.slideGrip(b.gripPoint(), Eigen::Matrix3d::Identity()));
  EXPECT_EQ(b.gripBond().pointCount(), a.gripBond().pointCount());
  EXPECT_EQ(b.gripBond().cellCount(), a.gripBond().cellCount());
  EXPECT_NEAR(b.gripBond().area(), a.gripBond().area(), 1e-9 * a.gripBond().area());
  core::Wrench wa, wb;
  for (int k = 0; k < 50; ++k) {
    wa = a.step(lifted(scene.tip, Eigen::Vector3d(0.02 * k, 0, -0.04 * k)));
    wb = b.step(lifted(scene.tip, Eigen::Vector3d(0.02 * k, 0, -0.04 * k)));
  }
  EXPECT_GT(wa.force.norm(), 50.0);
  EXPECT_NEAR((wa.force - wb.force).norm(), 0.0, 1e-6 * wa.force.norm());
}

TEST(GraspSlide, AMovedFootprintHoldsOtherMaterialWithoutAllocating) {
  TissueSphereScene scene;
  core::Grasp grasp(scene.bvh, scene.settings);
  ASSERT_EQ(grasp.begin(scene.tip).status, core::GraspStatus::Started);
  const core::SurfaceBond& bond = grasp.gripBond();
  const int points = bond.pointCount();
  // 3 mm along +x on the sphere's top: turned by the normal's 3/45 rad.
  const double angle = 3.0 / 45.0;
  const Eigen::Vector3d to = 45.0 * Eigen::Vector3d(std::sin(angle), 0, std::cos(angle));
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).matrix();
  const std::size_t before = allocationCountOnThisThread();
  ASSERT_TRUE(grasp.slideGrip(to, turn));
  EXPECT_EQ(allocationCountOnThisThread() - before, 0u);
  EXPECT_EQ(grasp.gripPoint(), to);
  EXPECT_EQ(bond.referencePoint(), to);
  EXPECT_EQ(bond.pointCount(), points);  // all of it still in the finest level
  // At rest, the jaw 1 mm off along x from the new reference: the bond pulls it back along -x
  // alone, the footprint being symmetric about the x-z plane there.
  const core::Wrench w = bond.wrench(grasp.lattice().restPositions, to + Eigen::Vector3d(1, 0, 0),
                                     Eigen::Matrix3d::Identity());
  EXPECT_LT(w.force.x(), 0.0);
  EXPECT_NEAR(w.force.y(), 0.0, 1e-9 * std::abs(w.force.x()));
  // Off the lattice: refused, the footprint as it was.
  EXPECT_FALSE(grasp.slideGrip(Eigen::Vector3d(500, 0, 0), Eigen::Matrix3d::Identity()));
  EXPECT_EQ(grasp.gripPoint(), to);
  EXPECT_EQ(bond.pointCount(), points);
}

// The lattice's trilinear field at rest point p: its deformed position, and its velocity.
struct FieldAt {
  Eigen::Vector3d x = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  bool inside = false;
};
FieldAt fieldAt(const core::Grasp& grasp, const Eigen::Vector3d& p) {
  FieldAt f;
  Eigen::Vector3d rst;
  const int cell = grasp.lattice().locate(p, rst);
  if (cell < 0) return f;
  f.inside = true;
  for (int c = 0; c < 8; ++c) {
    const double w = core::trilinearWeight(c, rst);
    const int n = grasp.lattice().cellNodes[cell][c];
    f.x += w * grasp.solver().positions().col(n);
    f.v += w * grasp.solver().velocities().col(n);
  }
  return f;
}

TEST(GraspSlide, ALatticeAtRestHandsOverRest) {
  TissueSphereScene scene;
  core::Grasp a(scene.bvh, scene.settings), b(scene.bvh, scene.settings);
  ASSERT_EQ(a.begin(scene.tip).status, core::GraspStatus::Started);
  const Eigen::Vector3d anchor = a.gridAnchor() + Eigen::Vector3d(5, 0, 0);
  ASSERT_EQ(b.begin(lifted(scene.tip, Eigen::Vector3d(5, 0, 0)), &anchor).status,
            core::GraspStatus::Started);
  b.takeDeformation(a);
  EXPECT_EQ((b.solver().positions() - b.lattice().restPositions).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(b.solver().velocities().cwiseAbs().maxCoeff(), 0.0);
}

TEST(GraspSlide, ALatticeLaidAWholeStepAlongTakesOverTheShapeAndMotion) {
  TissueSphereScene scene;
  core::Grasp a(scene.bvh, scene.settings), b(scene.bvh, scene.settings);
  ASSERT_EQ(a.begin(scene.tip).status, core::GraspStatus::Started);
  // Pressed 3 mm in and dragged 2 mm along x over 60 ticks: moving still at the end.
  for (int k = 1; k <= 60; ++k)
    a.step(lifted(scene.tip, Eigen::Vector3d(2.0 * k / 60, 0, -3.0 * k / 60)));
  ASSERT_GT(a.solver().velocities().colwise().norm().maxCoeff(), 1.0);  // [mm/s]
  // Laid 5 mm along x: its 2.5 and 5 mm levels on a's nodes, its 10 mm level not.
  const Eigen::Vector3d anchor = a.gridAnchor() + Eigen::Vector3d(5, 0, 0);
  const Eigen::Vector3d to = 45.0 * Eigen::Vector3d(std::sin(5.0 / 45), 0, std::cos(5.0 / 45));
  core::Pose tip;
  tip.position = to;
  ASSERT_EQ(b.begin(tip, &anchor).status, core::GraspStatus::Started);
  EXPECT_TRUE(b.gridAnchor().isApprox(anchor, 1e-12));
  const std::size_t before = allocationCountOnThisThread();
  b.takeDeformation(a);
  EXPECT_EQ(allocationCountOnThisThread() - before, 0u);
  // Within 8 mm of where b was laid both lattices' finest cells hold the surface, on the same
  // nodes: the shape and the motion there carry over to round-off.
  int compared = 0;
  double worstX = 0.0, worstV = 0.0, moved = 0.0;
  for (int v = 0; v < scene.mesh.vertexCount(); ++v) {
    const Eigen::Vector3d p = scene.mesh.positions().col(v);
    if ((p - to).norm() > 8.0) continue;
    const FieldAt fa = fieldAt(a, p), fb = fieldAt(b, p);
    ASSERT_TRUE(fa.inside && fb.inside);
    worstX = std::max(worstX, (fa.x - fb.x).norm());
    worstV = std::max(worstV, (fa.v - fb.v).norm());
    moved = std::max(moved, (fa.x - p).norm());
    ++compared;
  }
  EXPECT_GE(compared, 5);
  EXPECT_GT(moved, 1.0);  // the surface there had moved [mm]
  EXPECT_LT(worstX, 1e-9);
  EXPECT_LT(worstV, 1e-9 * a.solver().velocities().colwise().norm().maxCoeff());
}

TEST(GraspSlide, TheContactsOneStepStiffnessLiesBetweenTheTissuesAndTheBonds) {
  TissueSphereScene scene;
  core::Grasp grasp(scene.bvh, scene.settings);
  ASSERT_EQ(grasp.begin(scene.tip).status, core::GraspStatus::Started);
  // A disc of radius a bonded to a half-space, pushed sideways, static: 8 G a / (2 - nu)
  // (Mindlin 1949; Johnson, Contact Mechanics, 7.2), 44 mN/mm here. One implicit step answers
  // stiffer (the tissue around has not yet moved), and never stiffer than the bond itself.
  const double nu = scene.settings.poissonRatio, E = scene.settings.youngsModulus_kPa;
  const double mindlin = 8.0 * E / (2.0 * (1.0 + nu)) * scene.settings.jawRadius_mm / (2.0 - nu);
  std::printf("contact one-step stiffness %.0f mN/mm (Mindlin's static %.0f, bond %.0f)\n",
              grasp.contactStiffness(), mindlin, grasp.gripBond().stiffness());
  EXPECT_GT(grasp.contactStiffness(), mindlin);
  EXPECT_LT(grasp.contactStiffness(), grasp.gripBond().stiffness());
  // The measure leaves the lattice at rest: no force at the grasp's own pose.
  EXPECT_EQ((grasp.solver().positions() - grasp.lattice().restPositions).cwiseAbs().maxCoeff(),
            0.0);
  EXPECT_LT(grasp.step(scene.tip).force.norm(), 1e-9);
}

}  // namespace
}  // namespace palpa::test
