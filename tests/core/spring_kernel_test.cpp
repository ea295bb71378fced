#include "palpa/core/spring_kernel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "grasp_scenes.h"

namespace palpa::core {
namespace {

TEST(SpringKernel, StretchLogMatchesLibmAtEveryStretch) {
  // Inside the series' range and past both of its ends, where libm takes over.
  for (double x = 0.05; x < 3.0; x *= 1.0007) {
    EXPECT_NEAR(stretchLog(x), std::log(x), 2e-13 * std::max(1.0, std::abs(std::log(x)))) << x;
  }
  EXPECT_EQ(stretchLog(1.0), 0.0);
}

TEST(SpringKernel, ResponseIsTheTensionAndItsDerivative) {
  const double k = 3.0, l0 = 2.5;
  for (const SpringLaw law : {SpringLaw::Hooke, SpringLaw::Logarithmic}) {
    for (const double l : {0.5, 2.0, 2.5, 2.9, 4.0, 7.5}) {
      const SpringResponse r = springResponse(law, k, l0, 1.0 / l0, l, 1.0 / l);
      EXPECT_NEAR(r.tension, springTension(law, k, l0, l), 1e-12);
      EXPECT_NEAR(r.axial, springAxialStiffness(law, k, l0, l), 1e-12);
      // Central difference of the energy and of the tension.
      const double h = 1e-5;
      EXPECT_NEAR(r.tension,
                  (springEnergy(law, k, l0, l + h) - springEnergy(law, k, l0, l - h)) / (2 * h),
                  1e-6);
      EXPECT_NEAR(r.axial,
                  (springTension(law, k, l0, l + h) - springTension(law, k, l0, l - h)) / (2 * h),
                  1e-6);
    }
  }
}

TEST(LatticeSolver, ExtrapolatedGuessKeepsSmoothPullsToFewIterations) {
  // The corrected model on the sphere, pulled at 20 mm/s: the guess 2 v - v_prev leaves CG
  // little to do on most ticks. Counted, not timed.
  const test::TissueSphereScene scene;
  Grasp grasp(scene.bvh, scene.settings);
  const Pose tip = scene.tip;
  ASSERT_EQ(grasp.begin(tip).status, GraspStatus::Started);
  int total = 0, ticks = 0;
  for (int k = 1; k <= 500; ++k) {
    Pose p = tip;
    p.position.z() += 0.02 * k;
    grasp.step(p);
    ASSERT_EQ(grasp.lastStep().status, StepStatus::Ok);
    if (k > 20) {
      total += grasp.lastStep().iterations;
      ++ticks;
    }
  }
  EXPECT_LE(static_cast<double>(total) / ticks, 3.0);
}

TEST(LatticeSolver, AHeldPoseIteratesLittleAndStillComesToRest) {
  // A 10 mm pull of the sphere, then the hand still for 1.5 s: the right-hand side fades, and
  // CG must stop on the residual force (cgForceTolerance_mN) instead of iterating on a
  // tolerance relative to nothing; yet every step iterates, so the lattice settles. The first
  // 50 ms after the sudden stop are a transient of their own and not counted.
  const test::TissueSphereScene scene;
  Grasp grasp(scene.bvh, scene.settings);
  Pose p = scene.tip;
  ASSERT_EQ(grasp.begin(p).status, GraspStatus::Started);
  for (int k = 1; k <= 500; ++k) {
    p.position.z() = scene.tip.position.z() + 0.02 * k;
    grasp.step(p);
  }
  int most = 0, fewest = 1000;
  for (int k = 0; k < 1500; ++k) {
    grasp.step(p);
    if (k < 50) continue;
    most = std::max(most, grasp.lastStep().iterations);
    fewest = std::min(fewest, grasp.lastStep().iterations);
  }
  EXPECT_LE(most, 4);
  EXPECT_GE(fewest, 1);
  // Settled: the kinetic energy is a tiny fraction of the strain energy held.
  EXPECT_LT(grasp.solver().kineticEnergy(), 1e-6 * grasp.solver().potentialEnergy());
}

}  // namespace
}  // namespace palpa::core
