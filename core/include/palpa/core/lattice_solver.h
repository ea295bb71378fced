#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "palpa/core/lattice.h"
#include "palpa/core/surface_bond.h"

namespace palpa::core {

enum class Integrator {
  // Backward Euler, linearised once per step (Baraff & Witkin 1998), solved by Jacobi-
  // preconditioned conjugate gradients on the free degrees of freedom. Chosen by measurement
  // (tests/core/solver_stability_test.cpp, tests/bench): stable at 1 ms for 1 kPa to 1 MPa
  // and for finger jumps, and the cheapest of the stable schemes for soft tissue, where CG
  // needs 3-6 iterations. Its fixed point is the static equilibrium.
  ImplicitEuler,
  // Symplectic (semi-implicit) Euler: the explicit baseline, stable only for
  // dt < ~0.9 L / sqrt(E / rho) (method.md), kept to measure against.
  SymplecticEuler,
};

// The CG tolerance is loose on purpose: it bounds the error of one step's velocity update,
// not of the equilibrium (at rest the right-hand side vanishes, so the fixed point is exact),
// and 1e-4 is far below what a hand can feel (force JND ~7-10%). It halves the iterations
// of 1e-6 on the 16^3 benchmark. It is relative to the free system's own right-hand side,
// after the prescribed motion of constrained nodes is moved to it.
struct SolverSettings {
  Integrator integrator = Integrator::ImplicitEuler;
  double timeStep_s = 1e-3;     // a servo loop sets it to its period
  double damping_per_s = 20.0;  // mass-proportional damping c: force -c m v
  int maxCgIterations = 200;
  double cgTolerance = 1e-4;  // relative residual; see the note below
  // Residual forces below this need no solving [mN] (in the dynamic step, times dt): round-off
  // at rest must not set CG iterating on itself.
  double cgForceFloor_mN = 1e-9;
  // A step whose residual force is below this [mN, L2 over the free DOFs; times dt] is solved
  // enough, after at least one iteration: far below what a device renders (~1 mN), and it
  // keeps a held pose, whose right-hand side fades, from iterating on the relative tolerance
  // (8-9 iterations every few ticks). The one iteration keeps the damping acting: a step
  // that took its extrapolated guess unsolved kept that velocity, and the lattice drifted.
  double cgForceTolerance_mN = 0.02;
};

enum class StepStatus {
  Ok,
  NotConverged,  // CG hit its iteration cap; the step is still taken
  NonFinite,     // the state became NaN or infinite
  BadInput,      // the finger pose was not finite: the step was skipped
};

struct StepReport {
  StepStatus status = StepStatus::Ok;
  int iterations = 0;
};

// Owns the lattice's dynamic state and steps it. Everything is allocated in the
// constructor and in setCoupling(); step() allocates nothing, locks nothing and never
// throws. Degrees of freedom are constrained per node and axis to a target position:
// fixed nodes (all axes, at rest), the operation node (all axes, the finger), or a single
// axis (a frictionless plate in the calibration tests). Hanging nodes are no degrees of
// freedom: they follow their masters (x = T x_masters), and the solver works on T^T K T.
// Besides the springs, each cell may carry the volume term of Lattice::volumeModulus_kPa and
// the surface may be bonded to the jaw and to the organ's support (SurfaceBond).
// Four doubles in one register (a GCC and Clang vector extension): a node's (x, y, z, 0) or a
// spring's (n, kt) in the stiffness product.
using Double4 = double __attribute__((vector_size(32)));

class LatticeSolver {
 public:
  LatticeSolver(const Lattice& lattice, const SolverSettings& settings);

  // Constrain one axis of a node to a target [mm], or free it again.
  void constrainAxis(int node, int axis, double target) noexcept;
  void constrainNode(int node, const Eigen::Vector3d& target) noexcept;
  void freeNode(int node) noexcept;
  bool isConstrained(int node, int axis) const noexcept { return m_free(axis, node) == 0.0; }

  // Zero-length springs from anchors to nodes (the finger coupling, eq. 2) [mN/mm].
  void setCoupling(std::span<const int> nodes, std::span<const double> stiffness);
  void clearCoupling() noexcept;
  // The jaw's bond and the support's (both may be empty); the solver keeps the pointers.
  void setBonds(const SurfaceBond* grip, const SurfaceBond* support);
  // The jaw's pose for the next step: c [mm] and R, relative to its rest pose.
  void setGripPose(const Eigen::Vector3d& centre, const Eigen::Matrix3d& rotation) noexcept;
  const SurfaceBond* grip() const noexcept { return m_grip; }
  // The jaw's bond at `scale` times its stiffness (1 when set; less while the jaws open).
  void setGripScale(double scale) noexcept;
  // The wrench the jaw's bond exerts on the jaw at the current positions.
  Wrench gripWrench() const noexcept;
  // A second hand's jaws in the same lattice (null: none), stepped in the same solve as the
  // first's, with a pose of their own relative to their rest pose (c at the bond's reference
  // point, R = I when attached). Allocation-free: the bond is built beforehand and the solver
  // keeps the pointer. clearCoupling() leaves it; the second hand lets go by
  // setSecondGrip(nullptr).
  void setSecondGrip(const SurfaceBond* grip) noexcept;
  void setSecondGripPose(const Eigen::Vector3d& centre, const Eigen::Matrix3d& rotation) noexcept;
  Wrench secondGripWrench() const noexcept;
  const SurfaceBond* secondGrip() const noexcept { return m_second; }
  // 3 x #coupled anchor positions for the end of the next step [mm].
  Eigen::Matrix3Xd& couplingAnchors() noexcept { return m_anchors; }
  const Eigen::Matrix3Xd& couplingAnchors() const noexcept { return m_anchors; }
  std::span<const int> couplingNodes() const noexcept { return m_couplingNodes; }
  std::span<const double> couplingStiffness() const noexcept { return m_couplingStiffness; }

  // Advances one time step.
  StepReport step() noexcept;
  // Newton iterations to the static equilibrium for the current targets and anchors, until
  // the largest free force is below the tolerance [mN]. Used for references and tests.
  StepReport solveStatic(int maxIterations, double forceTolerance_mN) noexcept;
  // Plastic release: the current shape becomes the rest shape, velocities vanish.
  void adoptCurrentShape() noexcept;

  const Eigen::Matrix3Xd& positions() const noexcept { return m_x; }
  const Eigen::Matrix3Xd& velocities() const noexcept { return m_v; }
  void setPositions(const Eigen::Matrix3Xd& x) noexcept { m_x = x; }
  // A node's position [mm] and velocity [mm/s], the latter also CG's guess for the next step.
  void setNodeState(int node, const Eigen::Vector3d& x, const Eigen::Vector3d& v) noexcept {
    m_x.col(node) = x;
    m_v.col(node) = v;
    m_vPrevious.col(node) = v;
  }
  int nodeCount() const noexcept { return static_cast<int>(m_x.cols()); }
  const SolverSettings& settings() const noexcept { return m_settings; }

  // Every force on the nodes at the last force pass (springs, volume terms, coupling, bonds;
  // hanging nodes' on their masters), 3 x #nodes [mN]. After a converged solveStatic() the
  // free entries vanish and the constrained ones are the reactions' opposite.
  const Eigen::Matrix3Xd& lastForces() const noexcept { return m_f; }
  // Force the lattice springs exert on a node at the current positions [mN].
  Eigen::Vector3d springForceOn(int node) const noexcept;
  // Spring forces on every node at the current positions, 3 x #nodes [mN].
  void springForces(Eigen::Matrix3Xd& out) const noexcept;
  double kineticEnergy() const noexcept;    // [mN*mm = uJ]
  double potentialEnergy() const noexcept;  // springs, volume terms, coupling, bonds [mN*mm]

 private:
  // m_f and the linearisation (m_nx.., m_transverse, m_axialExcess, m_cellGradient) at the current
  // positions.
  void computeForces() noexcept;
  // The spring law over m_dx.. into m_nx.., m_tension, m_transverse and m_axialExcess; the fix-up
  // redoes the logarithmic springs outside stretchLog's series.
  void springLawPass(int springs) noexcept;
  void springLawFixUp(int springs) noexcept;
  // y = T^T K T u; sets u's hanging entries to T u first.
  void applyStiffness(Eigen::Matrix3Xd& u, Eigen::Matrix3Xd& y) noexcept;
  void prolongate(Eigen::Matrix3Xd& a) const noexcept;  // hanging entries from their masters
  void restrict(Eigen::Matrix3Xd& a) const noexcept;    // hanging entries onto their masters
  // Solves (a M + b K) u = rhs on the free DOFs by PCG. rhs is 3 x #nodes (its constrained
  // entries are ignored); on entry u holds the prescribed values on constrained DOFs and a
  // guess on free ones. The initial residual is the free part of rhs - (a M + b K) u.
  // `floor` is the residual below which nothing is solved, and `enough` the one below which
  // one iteration suffices, both in the units of rhs. m_r, m_z, m_p, m_q and m_diagInv are its
  // own scratch.
  int solve(double a, double b, const Eigen::Matrix3Xd& rhs, double floor, double enough,
            Eigen::Matrix3Xd& u) noexcept;
  void placeConstrained() noexcept;  // constrained DOFs on their targets, hanging nodes on T x
  void rebuildDiagonal() noexcept;   // m_diagK from the springs, cells, coupling and bonds
  StepReport stepImplicit() noexcept;
  StepReport stepSymplectic() noexcept;

  SolverSettings m_settings;
  // Springs, as structure of arrays.
  std::vector<int> m_springI, m_springJ;
  std::vector<double> m_stiffness;    // [mN/mm]
  std::vector<double> m_restLength;   // [mm]
  std::vector<double> m_inverseRest;  // [1/mm]
  // The last force pass, per spring (structure of arrays, so that the spring law vectorises):
  std::vector<double> m_dx, m_dy, m_dz;  // x_j - x_i [mm]
  std::vector<double> m_nx, m_ny, m_nz;  // unit directions
  std::vector<double> m_tension;         // [mN]
  std::vector<double> m_stretchY;        // Logarithmic: stretchLog's y, (l/l0 - 1) / (l/l0 + 1)
  // The stiffness product's blocks kt I + (ka - kt) n n^T (in single precision, with the
  // product split into gather, vectorised blocks and scatter, or with the force pass blocked
  // to stay in cache: measured no faster than in double, whole):
  std::vector<double> m_transverse;    // kt = max(0, f / l), the PSD-clamped geometric part
  std::vector<double> m_axialExcess;   // ka - kt, ka = df / dl [mN/mm]
  std::vector<Double4> m_blocks;       // (n, kt) per spring, the product's operand
  std::vector<Double4> m_in4, m_out4;  // #nodes: the product's padded u and y
  SpringLaw m_law = SpringLaw::Hooke;
  std::vector<int> m_ownerOffsets;  // #nodes + 1: springs [o[i], o[i+1]) have first node i
  std::vector<int> m_nodeSpringOffsets, m_nodeSprings;  // CSR: the springs at each node
  // Nodes.
  Eigen::VectorXd m_mass;                       // [kg]
  Eigen::Matrix3Xd m_x, m_v, m_target, m_free;  // positions, velocities, targets, 1 = free
  Eigen::Matrix3Xd m_vPrevious;                 // velocities a step earlier (CG's guess)
  // Volume terms, per cell: corners, kappa = lambda' w / V0 [mN/mm^5], rest volume [mm^3]
  // and the volume gradient at the last force pass (3 x 8 per cell [mm^2]).
  std::vector<std::array<int, 8>> m_cellNodes;
  std::vector<double> m_cellKappa, m_cellRestVolume;
  std::vector<Eigen::Matrix<double, 3, 8>> m_cellGradient;
  std::vector<HangingNode> m_hanging;
  std::vector<std::uint8_t> m_isHanging;  // #nodes
  // Bonds.
  const SurfaceBond* m_grip = nullptr;
  const SurfaceBond* m_support = nullptr;
  bool m_gripActive = false;
  double m_gripScale = 1.0;
  Eigen::Vector3d m_gripCentre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d m_gripRotation = Eigen::Matrix3d::Identity();
  const SurfaceBond* m_second = nullptr;  // the second hand's jaws
  Eigen::Vector3d m_secondCentre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d m_secondRotation = Eigen::Matrix3d::Identity();
  // Coupling.
  std::vector<int> m_couplingNodes;
  std::vector<double> m_couplingStiffness;
  Eigen::Matrix3Xd m_anchors;
  // Scratch, 3 x #nodes: the step's right-hand side M v + dt f and solution, and solve()'s.
  Eigen::Matrix3Xd m_f, m_u, m_rhs, m_r, m_z, m_p, m_q, m_diagInv;
  Eigen::Matrix3Xd m_diagRest;  // 3 x #nodes diagonal of the springs' K at rest [mN/mm]
  Eigen::Matrix3Xd m_diagK;     // the same plus the coupling: the preconditioner's K part
};

}  // namespace palpa::core
