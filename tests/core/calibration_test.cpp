#include "palpa/core/calibration.h"

#include <gtest/gtest.h>

#include "lattice_fixtures.h"
#include "palpa/core/lattice_solver.h"

namespace palpa::core {
namespace {

// method.md, "Calibration": C11 = 28/3, C12 = C44 = 10/3 (units k / L) give
// E = C11 - 2 C12^2 / (C11 + C12) = 144/19 and nu = C12 / (C11 + C12) = 5/19.
TEST(Calibration, LatticeFactorMatchesTheAnalyticModulus) {
  EXPECT_NEAR(latticeModulusFactor(), 144.0 / 19.0, 1e-6);
  EXPECT_NEAR(latticePoissonRatio(), 5.0 / 19.0, 1e-6);
}

TEST(Calibration, BlocksBetweenFrictionlessPlatesGiveBackTheRequestedModulus) {
  for (const int n : {4, 8}) {
    for (const double E : {1.0, 5.0, 1000.0}) {
      const double k = springConstantFor(E, 10.0, Calibration::Lattice);
      // 1% strain: small, but not so small that the finite-strain part goes unseen.
      const double measured = measureBlockModulus(n, 10.0, k, 0.01);
      EXPECT_NEAR(measured / E, 1.0, 0.02) << n << "^3 block, E = " << E << " kPa";
    }
  }
}

TEST(Calibration, PaperConstantIsAboutOnePointSixTimesTooStiff) {
  const double E = 10.0;  // the paper's experiments
  const double k = springConstantFor(E, 10.0, Calibration::Paper);
  EXPECT_NEAR(k, E * 10.0 / 4.64, 1e-12);
  const double measured = measureBlockModulus(4, 10.0, k, 0.001);
  EXPECT_NEAR(measured / E, 144.0 / 19.0 / 4.64, 0.02);
  EXPECT_NEAR(effectiveModulus(k, 10.0) / E, 144.0 / 19.0 / 4.64, 1e-6);
}

TEST(Calibration, DynamicSolverSettlesOnTheCalibratedModulus) {
  // The same compression reached by time stepping instead of the static solve: the
  // implicit integrator's fixed point is the static equilibrium.
  const int n = 4;
  const double L = 10.0;
  const double E = 5.0;
  const double strain = 0.005;
  Lattice lattice = test::makeBlock(n, L, E);
  std::fill(lattice.fixed.begin(), lattice.fixed.end(), 0);
  SolverSettings settings;
  settings.damping_per_s = 50.0;
  LatticeSolver solver(lattice, settings);
  std::vector<int> top;
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    const Eigen::Vector3i g = lattice.nodeGrid[node];
    if (g.z() == 0) solver.constrainAxis(node, 2, 0.0);
    if (g.z() == n) {
      solver.constrainAxis(node, 2, n * L * (1.0 - strain));
      top.push_back(node);
    }
  }
  solver.constrainAxis(lattice.nodeAt({0, 0, 0}), 0, 0.0);
  solver.constrainAxis(lattice.nodeAt({0, 0, 0}), 1, 0.0);
  solver.constrainAxis(lattice.nodeAt({n, 0, 0}), 1, 0.0);
  for (int tick = 0; tick < 3000; ++tick) ASSERT_EQ(solver.step().status, StepStatus::Ok);
  double force = 0.0;
  for (const int node : top) force += solver.springForceOn(node).z();
  const double area = n * L * n * L;
  EXPECT_NEAR(force / (area * strain) / E, 1.0, 0.02);
}

}  // namespace
}  // namespace palpa::core
