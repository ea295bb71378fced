// Jaws that hold by friction: on the tissue sphere grasped on top (jaw plane horizontal), a
// pull along x slides the jaws once it passes 2 mu F_grip, a tighter grip holds the same pull,
// and a slide of one jaw radius means the tissue has left the jaws.
#include <gtest/gtest.h>

#include "grasp_scenes.h"

namespace palpa::core {
namespace {

struct Pull {
  double firstSlidePull_mN = 0.0;  // the pull along the plane on the first tick that slid
  double lastStillPull_mN = 0.0;   // the largest before it
  double plateauMin_mN = 1e300, plateauMax_mN = 0.0;  // the hand's pull while sliding
  double slip_mm = 0.0;
  double force_mN = 0.0;  // along x at the end
  bool left = false;
};

// Pulls the jaws along x by `by` mm over `ticks` ticks at grip `grip_mN`.
Pull pullAlong(double grip_mN, double by, int ticks, JawSurface surface = JawSurface::Profiled) {
  test::TissueSphereScene scene;
  scene.settings.jaws.surface = surface;
  Grasp grasp(scene.bvh, scene.settings);
  EXPECT_EQ(grasp.begin(scene.tip).status, GraspStatus::Started);
  grasp.setGrip(grip_mN);
  Pull out;
  for (int k = 1; k <= ticks; ++k) {
    Pose tip = scene.tip;
    tip.position.x() += by * k / ticks;
    const Wrench w = grasp.step(tip);
    const double along = w.force.head<2>().norm();
    if (grasp.sliding()) {
      if (out.firstSlidePull_mN == 0.0) out.firstSlidePull_mN = grasp.jawPull_mN();
      out.plateauMin_mN = std::min(out.plateauMin_mN, along);
      out.plateauMax_mN = std::max(out.plateauMax_mN, along);
    } else if (out.firstSlidePull_mN == 0.0) {
      out.lastStillPull_mN = std::max(out.lastStillPull_mN, grasp.jawPull_mN());
    }
    out.force_mN = -w.force.x();
    if (grasp.tissueLeft()) {
      out.left = true;
      break;
    }
  }
  out.slip_mm = grasp.slip().norm();
  return out;
}

TEST(JawFriction, JawsSlipWhenThePullAlongTheJawPlanePassesTwiceMuTimesTheGrip) {
  // The sphere's 5 kPa pulls back ~10 mN per mm along x: a light grip.
  const double grip = 10.0, hold = 2.0 * 0.8 * grip;  // profiled jaws: 16 mN
  const Pull p = pullAlong(grip, 4.0, 2000);
  // Held up to the limit, sliding from it, and the hand then feels the limit.
  EXPECT_GT(p.firstSlidePull_mN, hold);
  EXPECT_LT(p.firstSlidePull_mN, 1.03 * hold);
  EXPECT_LT(p.lastStillPull_mN, hold);
  EXPECT_GT(p.lastStillPull_mN, 0.97 * hold);
  EXPECT_GT(p.plateauMin_mN, 0.97 * hold);
  EXPECT_LT(p.plateauMax_mN, 1.03 * hold);
  EXPECT_GT(p.slip_mm, 0.5);
  EXPECT_FALSE(p.left);
}

TEST(JawFriction, SmoothJawsHoldLessThanProfiledOnes) {
  const double grip = 80.0, hold = 2.0 * 0.11 * grip;  // 17.6 mN
  const Pull p = pullAlong(grip, 4.0, 2000, JawSurface::Smooth);
  EXPECT_GT(p.firstSlidePull_mN, hold);
  EXPECT_LT(p.firstSlidePull_mN, 1.03 * hold);
}

TEST(JawFriction, ATighterGripHoldsTheSamePull) {
  const Pull loose = pullAlong(10.0, 4.0, 2000);
  const Pull tight = pullAlong(100.0, 4.0, 2000);
  EXPECT_GT(loose.slip_mm, 0.5);
  EXPECT_EQ(tight.slip_mm, 0.0);
  // Held, the tissue pulls back harder than the loose jaws' limit.
  EXPECT_GT(tight.force_mN, 1.2 * 2.0 * 0.8 * 10.0);
}

TEST(JawFriction, TheTissueLeavesTheJawsAfterSlidingOneJawRadius) {
  const Pull p = pullAlong(5.0, 20.0, 4000);
  EXPECT_TRUE(p.left);
  EXPECT_GT(p.slip_mm, 5.0);         // the default jaw radius
  EXPECT_LT(p.slip_mm, 5.0 + 0.05);  // by no more than a tick's slide
}

TEST(JawFriction, WithoutAGripSetTheJawsHoldAnyPull) {
  test::TissueSphereScene scene;
  Grasp grasp(scene.bvh, scene.settings);
  ASSERT_EQ(grasp.begin(scene.tip).status, GraspStatus::Started);
  for (int k = 1; k <= 1000; ++k) {
    Pose tip = scene.tip;
    tip.position.x() += 6.0 * k / 1000;
    grasp.step(tip);
    ASSERT_FALSE(grasp.sliding());
  }
  EXPECT_EQ(grasp.slip().norm(), 0.0);
  EXPECT_NEAR((grasp.jawCentre() - Eigen::Vector3d(6.0, 0, 45)).norm(), 0.0, 1.0);
}

}  // namespace
}  // namespace palpa::core
