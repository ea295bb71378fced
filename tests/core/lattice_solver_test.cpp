#include "palpa/core/lattice_solver.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstring>
#include <random>

#include "alloc_counter.h"
#include "grasp_scenes.h"
#include "lattice_fixtures.h"

namespace palpa::core {
namespace {

using test::CubeTopScene;

TEST(SpringLattice, RestStateHasZeroForce) {
  CubeTopScene scene;
  ASSERT_EQ(scene.start.status, GraspStatus::Started);
  const Eigen::Matrix3Xd rest = scene.grasp.lattice().restPositions;
  for (int tick = 0; tick < 200; ++tick) {
    const Wrench w = scene.grasp.step(scene.tip);
    ASSERT_LT(w.force.norm(), 1e-9);
    ASSERT_LT(w.torque.norm(), 1e-9);
  }
  EXPECT_LT((scene.grasp.solver().positions() - rest).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SpringLattice, InternalForcesObeyNewtonsThirdLaw) {
  const Lattice lattice = test::makeBlock(4, 10.0, 5.0);
  LatticeSolver solver(lattice, SolverSettings{});
  std::mt19937 random(7);
  std::uniform_real_distribution<double> jitter(-3.0, 3.0);
  Eigen::Matrix3Xd x = lattice.restPositions;
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] += jitter(random);
  solver.setPositions(x);
  Eigen::Matrix3Xd forces;
  solver.springForces(forces);
  const Eigen::Vector3d sum = forces.rowwise().sum();
  // Each spring pushes its two ends equally and oppositely, and along the line between them,
  // so the forces also have no net moment.
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    moment += x.col(node).cross(forces.col(node));
  }
  EXPECT_GT(forces.norm(), 1.0);
  EXPECT_LT(sum.norm(), 1e-10 * forces.norm());
  EXPECT_LT(moment.norm(), 1e-9 * forces.norm() * 40.0);
}

TEST(SpringLattice, HandForceIsBalancedByTheSupports) {
  // At equilibrium the tissue's supports carry what the finger pulls: the force on the hand
  // equals minus the load on the fixed nodes (springs plus coupling springs there).
  CubeTopScene scene;
  const Wrench w = scene.grasp.settle(scene.moved({1.0, 0.5, 3.0}));
  ASSERT_EQ(scene.grasp.lastStepStatus(), StepStatus::Ok);
  const Lattice& lattice = scene.grasp.lattice();
  const LatticeSolver& solver = scene.grasp.solver();
  Eigen::Matrix3Xd forces;
  solver.springForces(forces);
  for (size_t c = 0; c < solver.couplingNodes().size(); ++c) {
    const int node = solver.couplingNodes()[c];
    forces.col(node) += solver.couplingStiffness()[c] *
                        (solver.couplingAnchors().col(c) - solver.positions().col(node));
  }
  Eigen::Vector3d supportLoad = Eigen::Vector3d::Zero();
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    if (lattice.fixed[node]) supportLoad += forces.col(node);
  }
  EXPECT_GT(w.force.norm(), 10.0);
  EXPECT_LT((w.force + supportLoad).norm(), 1e-6 * w.force.norm());
}

TEST(SpringLattice, PullForceIsLinearInSmallStrainAndOpposesThePull) {
  CubeTopScene scene;
  std::vector<double> d, f;
  for (int k = 1; k <= 10; ++k) {
    const double pull = 0.05 * k;  // up to 0.5 mm on 10 mm cells
    const Wrench w = scene.grasp.settle(scene.moved({0, 0, pull}));
    ASSERT_EQ(scene.grasp.lastStepStatus(), StepStatus::Ok);
    EXPECT_LT(w.force.z(), 0.0);  // the device pushes the hand back down
    EXPECT_LT(w.force.head<2>().norm(), 1e-6 * std::abs(w.force.z()));
    d.push_back(pull);
    f.push_back(-w.force.z());
  }
  // Least-squares line through the points, and its coefficient of determination.
  const Eigen::Map<const Eigen::VectorXd> x(d.data(), d.size()), y(f.data(), f.size());
  const double xm = x.mean();
  const double ym = y.mean();
  const double slope =
      ((x.array() - xm) * (y.array() - ym)).sum() / (x.array() - xm).square().sum();
  const double residual = ((y.array() - ym) - slope * (x.array() - xm)).square().sum();
  const double r2 = 1.0 - residual / (y.array() - ym).square().sum();
  EXPECT_GT(r2, 0.999);
  EXPECT_GT(slope, 0.0);
}

TEST(SpringLattice, TwistAboutTheNormalGivesAxialTorqueAndNoNetForce) {
  CubeTopScene scene;
  const double angle = 5.0 * M_PI / 180.0;
  const Wrench w = scene.grasp.settle(scene.moved({0, 0, 0}, angle));
  ASSERT_EQ(scene.grasp.lastStepStatus(), StepStatus::Ok);
  // The tissue resists the turn: the torque on the hand is about -z.
  EXPECT_LT(w.torque.z(), 0.0);
  EXPECT_GT(std::abs(w.torque.z()), 1.0);
  EXPECT_LT(w.torque.head<2>().norm(), 1e-6 * std::abs(w.torque.z()));
  // By the four-fold symmetry of the scene, no sideways force; along the axis only a
  // second-order one (the turned springs lengthen). Compare with the torque over the reach.
  const double scale = std::abs(w.torque.z()) / 15.0;
  EXPECT_LT(w.force.head<2>().norm(), 1e-6 * scale) << w.force.transpose();
  EXPECT_LT(std::abs(w.force.z()), 0.05 * scale) << w.force.transpose();
}

TEST(SpringLattice, HeldFingerConvergesToTheStaticForce) {
  // Liver-like tissue, pulled 10 mm in 0.5 s and held: within 1% of the static force
  // after 2 s of holding.
  CubeTopScene scene(5.0);
  CubeTopScene reference(5.0);
  const Wrench target = reference.grasp.settle(reference.moved({0, 0, 10.0}));
  Wrench w;
  for (int tick = 1; tick <= 500; ++tick)
    w = scene.grasp.step(scene.moved({0, 0, 10.0 * tick / 500.0}));
  for (int tick = 0; tick < 2000; ++tick) w = scene.grasp.step(scene.moved({0, 0, 10.0}));
  EXPECT_GT(target.force.norm(), 10.0);
  EXPECT_LT((w.force - target.force).norm(), 0.01 * target.force.norm());
}

std::vector<double> runScript(double youngsModulus) {
  CubeTopScene scene(youngsModulus);
  std::vector<double> out;
  for (int tick = 0; tick < 1500; ++tick) {
    const double t = tick * 1e-3;
    const Wrench w = scene.grasp.step(scene.moved({2.0 * std::sin(3 * t), 0.0, 8.0 * t}, 0.4 * t));
    out.insert(out.end(),
               {w.force.x(), w.force.y(), w.force.z(), w.torque.x(), w.torque.y(), w.torque.z()});
  }
  return out;
}

TEST(SpringLattice, SameInputGivesBitIdenticalOutput) {
  const std::vector<double> a = runScript(5.0);
  const std::vector<double> b = runScript(5.0);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  EXPECT_GT(std::abs(a[a.size() - 4]), 1.0);  // the run did pull on something
}

TEST(SpringLattice, StepAllocatesNothing) {
  for (const Integrator integrator : {Integrator::ImplicitEuler, Integrator::SymplecticEuler}) {
    CubeTopScene scene;
    core::GraspSettings settings = scene.grasp.settings();
    settings.solver.integrator = integrator;
    core::Grasp grasp(scene.bvh, settings);
    ASSERT_EQ(grasp.begin(scene.tip).status, GraspStatus::Started);
    LatticeSnapshot snapshot;
    snapshot.positions.resize(3, grasp.lattice().nodeCount());
    const std::size_t before = test::allocationCount();
    double sink = 0.0;
    for (int tick = 0; tick < 10000; ++tick) {
      grasp.snapshot(snapshot);  // what the loop publishes to the renderer each tick
      const double t = tick * 1e-3;
      const Pose p =
          scene.moved({1.5 * std::sin(2 * t), 0.0, 1.5 * std::sin(t)}, 0.2 * std::sin(t));
      sink += grasp.step(p).force.z();
      if (tick == 9000) grasp.release();  // releasing and relaxing allocate nothing either
    }
    EXPECT_EQ(test::allocationCount(), before);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

TEST(SpringLattice, ElasticReleaseRelaxesBackToRest) {
  CubeTopScene scene;
  const Eigen::Matrix3Xd rest = scene.grasp.lattice().restPositions;
  for (int tick = 1; tick <= 300; ++tick) scene.grasp.step(scene.moved({0, 0, 5.0 * tick / 300.0}));
  EXPECT_GT((scene.grasp.solver().positions() - rest).cwiseAbs().maxCoeff(), 4.0);
  scene.grasp.release();
  EXPECT_EQ(scene.grasp.state(), GraspState::Relaxing);
  int ticks = 0;
  while (scene.grasp.state() == GraspState::Relaxing && ticks < 20000) {
    const Wrench w = scene.grasp.step(scene.tip);
    EXPECT_EQ(w.force.norm(), 0.0);
    ++ticks;
  }
  EXPECT_EQ(scene.grasp.state(), GraspState::Idle);
  EXPECT_LT((scene.grasp.solver().positions() - rest).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(SpringLattice, ALatticeThatNeverComesToRestIsDroppedAfterThreeSeconds) {
  // Symplectic Euler without damping keeps the released lattice ringing for ever: the grasp
  // still ends, so that the servo thread does not step it for ever.
  CubeTopScene scene;
  GraspSettings settings = CubeTopScene::settingsFor(5.0, 4, 10.0);
  settings.solver.integrator = Integrator::SymplecticEuler;
  settings.solver.damping_per_s = 0.0;
  scene.grasp = Grasp(scene.bvh, settings);
  ASSERT_EQ(scene.grasp.begin(scene.tip).status, GraspStatus::Started);
  for (int tick = 1; tick <= 300; ++tick) scene.grasp.step(scene.moved({0, 0, 5.0 * tick / 300.0}));
  scene.grasp.release();
  int ticks = 0;
  double lateSpeed = 0.0;
  while (scene.grasp.state() == GraspState::Relaxing && ticks < 20000) {
    scene.grasp.step(scene.tip);
    if (++ticks > 2900) {
      lateSpeed = std::max(lateSpeed, scene.grasp.solver().velocities().cwiseAbs().maxCoeff());
    }
  }
  EXPECT_EQ(ticks, 3000);
  EXPECT_GT(lateSpeed, 1.0);  // [mm/s]: it was still ringing
}

// The dense stiffness K (3N x 3N) and spring forces F (3N) of a lattice at positions x,
// written out from the spring laws: per spring, d = x_j - x_i, l = |d|, n = d / l, tension f
// (Hooke k (l - l0), logarithmic k l0 ln(l / l0)), ka = df/dl, kt = max(0, f) / l, and the
// block B = kt I + (ka - kt) n n^T on the relative motion.
struct DenseSystem {
  Eigen::MatrixXd stiffness;
  Eigen::VectorXd forces;
};
DenseSystem denseSystem(const Lattice& lattice, const Eigen::Matrix3Xd& x) {
  const int dofs = 3 * lattice.nodeCount();
  DenseSystem out{Eigen::MatrixXd::Zero(dofs, dofs), Eigen::VectorXd::Zero(dofs)};
  for (const Spring& s : lattice.springs) {
    const Eigen::Vector3d d = x.col(s.j) - x.col(s.i);
    const double l = d.norm(), k = s.stiffness, l0 = s.restLength;
    const Eigen::Vector3d n = d / l;
    const bool hooke = lattice.springLaw == SpringLaw::Hooke;
    const double f = hooke ? k * (l - l0) : k * l0 * std::log(l / l0);
    const double ka = hooke ? k : k * l0 / l;
    const double kt = std::max(0.0, f) / l;
    const Eigen::Matrix3d block = kt * Eigen::Matrix3d::Identity() + (ka - kt) * n * n.transpose();
    out.stiffness.block<3, 3>(3 * s.i, 3 * s.i) += block;
    out.stiffness.block<3, 3>(3 * s.j, 3 * s.j) += block;
    out.stiffness.block<3, 3>(3 * s.i, 3 * s.j) -= block;
    out.stiffness.block<3, 3>(3 * s.j, 3 * s.i) -= block;
    out.forces.segment<3>(3 * s.i) += f * n;
    out.forces.segment<3>(3 * s.j) -= f * n;
  }
  return out;
}

// Solves (a M + b K) u = rhs densely by LDLT on the free DOFs (those of nodes not fixed),
// with u = uFixed on the fixed ones.
Eigen::VectorXd denseSolve(const Lattice& lattice, const Eigen::MatrixXd& stiffness, double a,
                           double b, const Eigen::VectorXd& rhs, const Eigen::VectorXd& uFixed) {
  const int dofs = 3 * lattice.nodeCount();
  Eigen::MatrixXd system = b * stiffness;
  for (int dof = 0; dof < dofs; ++dof) system(dof, dof) += a * lattice.nodeMass[dof / 3];
  std::vector<int> free, fixed;
  for (int dof = 0; dof < dofs; ++dof) (lattice.fixed[dof / 3] ? fixed : free).push_back(dof);
  const Eigen::VectorXd uc = uFixed(fixed);
  const Eigen::VectorXd freeRhs = rhs(free) - system(free, fixed) * uc;
  const Eigen::MatrixXd freeSystem = system(free, free);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(freeSystem);
  const Eigen::VectorXd solved = ldlt.solve(freeRhs);
  Eigen::VectorXd u = uFixed;
  u(free) = solved;
  return u;
}

SolverSettings tightCg() {
  SolverSettings s;
  s.cgTolerance = 1e-13;
  s.cgForceFloor_mN = 0.0;
  s.cgForceTolerance_mN = 0.0;
  s.maxCgIterations = 1000;
  return s;
}

Eigen::Matrix3Xd jittered(const Lattice& lattice, double amplitude, bool fixedToo) {
  std::mt19937 random(11);
  std::uniform_real_distribution<double> jitter(-amplitude, amplitude);
  Eigen::Matrix3Xd x = lattice.restPositions;
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    if (lattice.fixed[node] && !fixedToo) continue;
    for (int axis = 0; axis < 3; ++axis) x(axis, node) += jitter(random);
  }
  return x;
}

TEST(LatticeSolver, ImplicitStepMatchesADenseLdltSolve) {
  // A 3^3 block of 10 mm cells (64 nodes, bottom fixed), every node moved up to 1.5 mm
  // (springs stretched by up to ~30%, past stretchLog's series for the logarithmic law) and
  // at rest: one backward Euler step solves
  //   (M (1 + dt c) + dt^2 K) v' = M v + dt f,  v' = (rest - x) / dt on the fixed nodes,
  // which CG at a 1e-13 relative residual must match to 1e-9 of |v'|.
  for (const SpringLaw law : {SpringLaw::Hooke, SpringLaw::Logarithmic}) {
    Lattice lattice = test::makeBlock(3, 10.0, 5.0);
    lattice.springLaw = law;
    const SolverSettings settings = tightCg();
    LatticeSolver solver(lattice, settings);
    const Eigen::Matrix3Xd x = jittered(lattice, 1.5, true);
    solver.setPositions(x);
    const DenseSystem dense = denseSystem(lattice, x);
    const double dt = settings.timeStep_s, c = settings.damping_per_s;
    const Eigen::Matrix3Xd prescribed = (lattice.restPositions - x) / dt;
    const Eigen::VectorXd expected =
        denseSolve(lattice, dense.stiffness, 1.0 + dt * c, dt * dt, dt * dense.forces,
                   Eigen::Map<const Eigen::VectorXd>(prescribed.data(), prescribed.size()));
    const StepReport report = solver.step();
    ASSERT_EQ(report.status, StepStatus::Ok);
    EXPECT_GT(report.iterations, 5);
    const Eigen::Map<const Eigen::VectorXd> v(solver.velocities().data(),
                                              solver.velocities().size());
    EXPECT_GT(expected.norm(), 1e3);  // [mm/s]: the fixed nodes jump back, the rest follow
    EXPECT_LT((v - expected).norm(), 1e-9 * expected.norm())
        << "law " << static_cast<int>(law) << ", " << report.iterations << " iterations";
  }
}

TEST(LatticeSolver, StaticNewtonStepMatchesADenseLdltSolve) {
  // The static solve's Newton step (M / tau^2 + K) u = f, tau = 10 s, with u = 0 on the
  // fixed nodes, from the same block with its free nodes moved up to 1.5 mm: one iteration
  // of solveStatic moves the free nodes by u, to 1e-8 of |u|.
  for (const SpringLaw law : {SpringLaw::Hooke, SpringLaw::Logarithmic}) {
    Lattice lattice = test::makeBlock(3, 10.0, 5.0);
    lattice.springLaw = law;
    LatticeSolver solver(lattice, tightCg());
    const Eigen::Matrix3Xd x = jittered(lattice, 1.5, false);
    solver.setPositions(x);
    const DenseSystem dense = denseSystem(lattice, x);
    const Eigen::VectorXd expected =
        denseSolve(lattice, dense.stiffness, 1.0 / (10.0 * 10.0), 1.0, dense.forces,
                   Eigen::VectorXd::Zero(3 * lattice.nodeCount()));
    const StepReport report = solver.solveStatic(1, 1e-12);
    EXPECT_EQ(report.status, StepStatus::NotConverged);  // one Newton step of several
    EXPECT_GT(report.iterations, 5);
    const Eigen::Matrix3Xd moved = solver.positions() - x;
    const Eigen::Map<const Eigen::VectorXd> u(moved.data(), moved.size());
    EXPECT_GT(expected.norm(), 1.0);  // [mm]
    EXPECT_LT((u - expected).norm(), 1e-8 * expected.norm())
        << "law " << static_cast<int>(law) << ", " << report.iterations << " iterations";
  }
}

TEST(SpringLattice, PlasticReleaseKeepsTheDeformation) {
  CubeTopScene scene;
  scene.grasp = Grasp(scene.bvh, [] {
    GraspSettings s = CubeTopScene::settingsFor(5.0, 4, 10.0);
    s.release = ReleaseMode::Plastic;
    return s;
  }());
  ASSERT_EQ(scene.grasp.begin(scene.tip).status, GraspStatus::Started);
  for (int tick = 1; tick <= 300; ++tick) scene.grasp.step(scene.moved({0, 0, 5.0 * tick / 300.0}));
  const Eigen::Matrix3Xd held = scene.grasp.solver().positions();
  scene.grasp.release();
  EXPECT_EQ(scene.grasp.state(), GraspState::Idle);
  // The kept shape is the new rest shape: no spring force anywhere.
  Eigen::Matrix3Xd forces;
  scene.grasp.solver().springForces(forces);
  EXPECT_LT(forces.cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ((scene.grasp.solver().positions() - held).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT((held - scene.grasp.lattice().restPositions).cwiseAbs().maxCoeff(), 4.0);
}

}  // namespace
}  // namespace palpa::core
