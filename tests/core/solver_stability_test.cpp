// The stability suite: hard inputs at the haptic time step (1 ms). Each case checks for
// NaN, for energy that stays bounded and does not grow while the finger holds still, and for
// a finite force.
#include <gtest/gtest.h>

#include <cmath>

#include "grasp_scenes.h"

namespace palpa::core {
namespace {

using test::CubeTopScene;

struct Trace {
  double maxEnergy = 0.0;
  double maxForce = 0.0;
  int nonFinite = 0;
  double energyAtHoldStart = 0.0;
  double largestHoldIncrease = 0.0;  // largest rise of energy over one tick while holding
  double finalEnergy = 0.0;
};

double energy(const Grasp& g) {
  return g.solver().kineticEnergy() + g.solver().potentialEnergy();
}

// Drives the scene with `pose(t)` for `moveTicks`, then holds the last pose for `holdTicks`.
template <class PoseAt>
Trace drive(CubeTopScene& scene, int moveTicks, int holdTicks, PoseAt pose) {
  Trace trace;
  Pose last = scene.tip;
  double previous = 0.0;
  for (int tick = 0; tick < moveTicks + holdTicks; ++tick) {
    if (tick < moveTicks) last = pose(tick);
    const Wrench w = scene.grasp.step(last);
    if (scene.grasp.lastStepStatus() == StepStatus::NonFinite || !w.force.allFinite()) {
      ++trace.nonFinite;
      continue;
    }
    const double e = energy(scene.grasp);
    trace.maxEnergy = std::max(trace.maxEnergy, e);
    trace.maxForce = std::max(trace.maxForce, w.force.norm());
    if (tick == moveTicks) trace.energyAtHoldStart = e;
    if (tick > moveTicks)
      trace.largestHoldIncrease = std::max(trace.largestHoldIncrease, e - previous);
    previous = e;
    trace.finalEnergy = e;
  }
  return trace;
}

void expectStableHold(const Trace& trace) {
  EXPECT_EQ(trace.nonFinite, 0);
  EXPECT_TRUE(std::isfinite(trace.maxEnergy));
  EXPECT_LE(trace.finalEnergy, trace.energyAtHoldStart * (1.0 + 1e-9) + 1e-12);
  // Energy never rises while the finger is still (beyond rounding).
  EXPECT_LE(trace.largestHoldIncrease, 1e-9 * trace.maxEnergy + 1e-12);
}

TEST(SolverStability, StiffMaterialOneMegapascal) {
  CubeTopScene scene(1000.0);
  ASSERT_EQ(scene.start.status, GraspStatus::Started);
  const Trace trace = drive(scene, 200, 1000, [&](int tick) {
    return scene.moved({0, 0, 2.0 * tick / 200.0});
  });
  expectStableHold(trace);
  // A 2 mm pull on 1 MPa tissue is a stiff spring, some N; but nowhere near a blow-up.
  EXPECT_GT(trace.maxForce, 1000.0);
  EXPECT_LT(trace.maxForce, 1e6);
}

TEST(SolverStability, WholeTissueRangeAtOneMillisecond) {
  // 1 kPa (softer than healthy liver) to 1 MPa (stiffer than the stomach wall), pulled 3 mm
  // and held: the force settles to the static one, which scales with E.
  double previousPerKpa = 0.0;
  for (const double E : {1.0, 10.0, 100.0, 1000.0}) {
    CubeTopScene scene(E);
    CubeTopScene reference(E);
    const Wrench target = reference.grasp.settle(reference.moved({0, 0, 3.0}));
    const Trace trace = drive(scene, 300, 2000, [&](int tick) {
      return scene.moved({0, 0, 3.0 * (tick + 1) / 300.0});
    });
    expectStableHold(trace);
    const Wrench held = scene.grasp.step(scene.moved({0, 0, 3.0}));
    EXPECT_LT((held.force - target.force).norm(), 0.01 * target.force.norm()) << E << " kPa";
    // Linear in E, up to the stiff coupling springs that do not scale with it.
    const double perKpa = target.force.norm() / E;
    if (previousPerKpa > 0.0) {
      EXPECT_LT(perKpa, previousPerKpa * 1.0001) << E << " kPa";
    }
    previousPerKpa = perKpa;
  }
}

TEST(SolverStability, ExplicitEulerDivergesOnStiffMaterialWhereImplicitHolds) {
  // The measurement behind the choice of integrator: at 1 MPa and 1 ms the explicit
  // scheme is far past its limit dt < ~0.9 L / sqrt(E / rho) = 0.3 ms (method.md).
  GraspSettings settings = CubeTopScene::settingsFor(1000.0, 4, 10.0);
  settings.solver.integrator = Integrator::SymplecticEuler;
  CubeTopScene scene(1000.0);
  Grasp explicitGrasp(scene.bvh, settings);
  ASSERT_EQ(explicitGrasp.begin(scene.tip).status, GraspStatus::Started);
  bool diverged = false;
  for (int tick = 0; tick < 500 && !diverged; ++tick) {
    const Wrench w = explicitGrasp.step(scene.moved({0, 0, 2.0 * std::min(tick, 200) / 200.0}));
    diverged = explicitGrasp.lastStepStatus() == StepStatus::NonFinite || w.force.norm() > 1e9;
  }
  EXPECT_TRUE(diverged);
}

TEST(SolverStability, ExplicitEulerIsFineOnSoftTissueWithinItsLimit) {
  // ...and on liver (limit ~4 ms for 10 mm cells, but the stiff coupling springs lower it)
  // it stays bounded too, so the comparison in the benchmarks is fair.
  GraspSettings settings = CubeTopScene::settingsFor(5.0, 4, 10.0);
  settings.solver.integrator = Integrator::SymplecticEuler;
  settings.alpha = 0.1;  // coupling h(0) = 100 mN/mm keeps sqrt(h/m) dt < 2
  CubeTopScene scene(5.0);
  Grasp explicitGrasp(scene.bvh, settings);
  ASSERT_EQ(explicitGrasp.begin(scene.tip).status, GraspStatus::Started);
  for (int tick = 0; tick < 1000; ++tick) {
    const Wrench w = explicitGrasp.step(scene.moved({0, 0, 5.0 * std::min(tick, 500) / 500.0}));
    ASSERT_NE(explicitGrasp.lastStepStatus(), StepStatus::NonFinite);
    ASSERT_LT(w.force.norm(), 1e5);
  }
}

TEST(SolverStability, TwentyMillimetreFingerJumpInOneTick) {
  CubeTopScene scene(5.0);
  const Trace trace = drive(scene, 1, 2000, [&](int) { return scene.moved({0, 0, 20.0}); });
  expectStableHold(trace);
  EXPECT_LT(trace.maxForce, 1e5);  // 100 N would be a blow-up for liver
}

TEST(SolverStability, HalfTurnTwist) {
  CubeTopScene scene(5.0);
  const Trace trace = drive(scene, 500, 1500, [&](int tick) {
    return scene.moved({0, 0, 0}, M_PI * (tick + 1) / 500.0, Eigen::Vector3d::UnitZ());
  });
  expectStableHold(trace);
  EXPECT_GT(trace.maxEnergy, 0.0);
}

TEST(SolverStability, HalfTurnTwistAboutASideAxis) {
  CubeTopScene scene(5.0);
  const Trace trace = drive(scene, 300, 1000, [&](int tick) {
    return scene.moved({0, 0, 3.0}, M_PI * (tick + 1) / 300.0, Eigen::Vector3d::UnitX());
  });
  expectStableHold(trace);
}

TEST(SolverStability, TenSecondHold) {
  CubeTopScene scene(5.0);
  const Trace trace = drive(scene, 500, 10000, [&](int tick) {
    return scene.moved({0, 0, 8.0 * (tick + 1) / 500.0});
  });
  expectStableHold(trace);
  // Held still for 10 s, the lattice has come to rest.
  EXPECT_LT(scene.grasp.solver().kineticEnergy(), 1e-12 * trace.maxEnergy + 1e-15);
}

}  // namespace
}  // namespace palpa::core
