// Grasp::slideGrip, the sliding probe's footprint embedded afresh (SurfaceBond::reembed), on
// the tissue model's sphere.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace palpa::test
