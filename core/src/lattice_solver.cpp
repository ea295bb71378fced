#include "palpa/core/lattice_solver.h"

#include <algorithm>
#include <cmath>

#include "palpa/core/hex_volume.h"

namespace palpa::core {
namespace {

double dot(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) noexcept {
  return (a.array() * b.array()).sum();
}

// Pseudo time step of the static solve: adds M / tau^2 to K so that free rigid modes stay
// solvable; with tau = 10 s it is ~1e-5 of a soft spring, so Newton still converges fast.
constexpr double kStaticTau_s = 10.0;

std::array<const double*, 8> cornersOf(const Eigen::Matrix3Xd& x,
                                       const std::array<int, 8>& nodes) noexcept {
  std::array<const double*, 8> out{};
  for (int c = 0; c < 8; ++c) out[c] = x.col(nodes[c]).data();
  return out;
}

// One spring's linearisation into the solver's per-spring arrays at index s. No restrict
// here: inlined into the loops below, whose restrict parameters these pointers are, a
// restrict of its own would hide from GCC that the stores do not alias the loads.
inline void store(const SpringLinearisation& l, int s, double* nx, double* ny, double* nz,
                  double* tension, double* kt, double* kc) noexcept {
  nx[s] = l.nx;
  ny[s] = l.ny;
  nz[s] = l.nz;
  tension[s] = l.tension;
  kt[s] = l.transverse;
  kc[s] = l.axialExcess;
}

// The spring law per spring (spring_kernel.h), on contiguous arrays (structure of arrays), so
// that it vectorises; the pointers are parameters because GCC honours restrict only there.
// The logarithmic law takes stretchLog's series whatever the stretch, and keeps y so that the
// springs outside the series' range can be redone; Hooke's leaves stretchY alone.
template <SpringLaw Law>
void springLaw(int springs, const double* __restrict dx, const double* __restrict dy,
               const double* __restrict dz, const double* __restrict stiffness,
               const double* __restrict rest, const double* __restrict inverseRest,
               double* __restrict nx, double* __restrict ny, double* __restrict nz,
               double* __restrict tension, double* __restrict kt, double* __restrict kc,
               double* __restrict stretchY) noexcept {
  for (int s = 0; s < springs; ++s) {
    if constexpr (Law == SpringLaw::Hooke) {
      store(hookeLinearisation(dx[s], dy[s], dz[s], stiffness[s], rest[s]), s, nx, ny, nz, tension,
            kt, kc);
    } else {
      const SeriesLinearisation l =
          logSeriesLinearisation(dx[s], dy[s], dz[s], stiffness[s], rest[s], inverseRest[s]);
      store(l.spring, s, nx, ny, nz, tension, kt, kc);
      stretchY[s] = l.stretchY;
    }
  }
}

}  // namespace

LatticeSolver::LatticeSolver(const Lattice& lattice, const SolverSettings& settings)
    : m_settings(settings) {
  const int nodes = lattice.nodeCount();
  const int springs = static_cast<int>(lattice.springs.size());
  m_springI.resize(springs);
  m_springJ.resize(springs);
  m_stiffness.resize(springs);
  m_restLength.resize(springs);
  m_law = lattice.springLaw;
  for (std::vector<double>* a : {&m_dx, &m_dy, &m_dz, &m_nx, &m_ny, &m_nz, &m_tension,
                                 &m_transverse, &m_axialExcess, &m_stretchY})
    a->assign(springs, 0.0);
  m_blocks.assign(springs, Double4{0.0, 0.0, 0.0, 0.0});
  m_in4.assign(nodes, Double4{0.0, 0.0, 0.0, 0.0});
  m_out4.assign(nodes, Double4{0.0, 0.0, 0.0, 0.0});
  // Springs grouped by their first node, so that the hot loops keep that node's sums in
  // registers instead of chaining loads and stores through memory.
  std::vector<int> order(springs);
  for (int s = 0; s < springs; ++s) order[s] = s;
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return lattice.springs[a].i < lattice.springs[b].i; });
  m_ownerOffsets.assign(nodes + 1, 0);
  for (int s = 0; s < springs; ++s) {
    const Spring& spring = lattice.springs[order[s]];
    m_springI[s] = spring.i;
    m_springJ[s] = spring.j;
    m_stiffness[s] = spring.stiffness;
    m_restLength[s] = spring.restLength;
    ++m_ownerOffsets[spring.i + 1];
  }
  for (int node = 0; node < nodes; ++node) m_ownerOffsets[node + 1] += m_ownerOffsets[node];
  m_inverseRest.resize(springs);
  for (int s = 0; s < springs; ++s) m_inverseRest[s] = 1.0 / m_restLength[s];
  m_nodeSpringOffsets.assign(nodes + 1, 0);
  for (int s = 0; s < springs; ++s) {
    ++m_nodeSpringOffsets[m_springI[s] + 1];
    ++m_nodeSpringOffsets[m_springJ[s] + 1];
  }
  for (int node = 0; node < nodes; ++node)
    m_nodeSpringOffsets[node + 1] += m_nodeSpringOffsets[node];
  m_nodeSprings.resize(m_nodeSpringOffsets[nodes]);
  std::vector<int> fill(m_nodeSpringOffsets.begin(), m_nodeSpringOffsets.end() - 1);
  for (int s = 0; s < springs; ++s) {
    m_nodeSprings[fill[m_springI[s]]++] = s;
    m_nodeSprings[fill[m_springJ[s]]++] = s;
  }
  m_x = lattice.restPositions;
  m_v.setZero(3, nodes);
  m_target = lattice.restPositions;
  m_free.setOnes(3, nodes);
  for (int node = 0; node < nodes; ++node) {
    if (lattice.fixed[node]) constrainNode(node, lattice.restPositions.col(node));
  }
  for (Eigen::Matrix3Xd* m : {&m_f, &m_u, &m_rhs, &m_r, &m_z, &m_p, &m_q, &m_diagInv, &m_diagRest,
                              &m_diagK, &m_vPrevious}) {
    m->setZero(3, nodes);
  }

  // Volume terms: lambda' w (dV / V0)^2 V0 / 2 = (kappa / 2) dV^2.
  if (lattice.volumeModulus_kPa != 0.0) {
    const int cells = lattice.cellCount();
    m_cellNodes = lattice.cellNodes;
    m_cellKappa.resize(cells);
    m_cellRestVolume.resize(cells);
    m_cellGradient.assign(cells, Eigen::Matrix<double, 3, 8>::Zero());
    for (int c = 0; c < cells; ++c) {
      const double weight = lattice.cellWeight.empty() ? 1.0 : lattice.cellWeight[c];
      m_cellRestVolume[c] = cellVolume(cornersOf(m_x, m_cellNodes[c]), m_cellGradient[c]);
      m_cellKappa[c] = lattice.volumeModulus_kPa * weight / m_cellRestVolume[c];
    }
  }

  // Hanging nodes carry no mass and no degree of freedom: their lumped mass goes to their
  // masters (the row sums of T^T M T).
  Eigen::VectorXd mass = Eigen::Map<const Eigen::VectorXd>(lattice.nodeMass.data(), nodes);
  m_hanging = lattice.hanging;
  m_isHanging.assign(nodes, 0);
  for (const HangingNode& h : m_hanging) {
    for (int m = 0; m < h.count; ++m) mass[h.masters[m]] += h.weights[m] * mass[h.node];
    mass[h.node] = 0.0;
    m_isHanging[h.node] = 1;
    m_free.col(h.node).setZero();
  }
  m_mass = mass;

  // The Jacobi preconditioner uses the diagonal of K at rest: k n n^T per spring, kappa g g^T
  // per cell. It is only a preconditioner, so it need not follow the deformation, and that
  // saves scattering it from every spring at every step.
  for (int s = 0; s < springs; ++s) {
    // At rest f = 0 and df/dl = k for both laws: the block is k n n^T.
    const Eigen::Vector3d d = m_x.col(m_springJ[s]) - m_x.col(m_springI[s]);
    const Eigen::Vector3d diagonal = springStiffnessDiagonal(springLinearisation(
        d.x(), d.y(), d.z(), springInverseLength(d.norm()), 0.0, m_stiffness[s]));
    m_diagRest.col(m_springI[s]) += diagonal;
    m_diagRest.col(m_springJ[s]) += diagonal;
  }
  for (size_t c = 0; c < m_cellKappa.size(); ++c) {
    for (int a = 0; a < 8; ++a) {
      m_diagRest.col(m_cellNodes[c][a]) += m_cellKappa[c] * m_cellGradient[c].col(a).cwiseAbs2();
    }
  }
  rebuildDiagonal();
}

void LatticeSolver::constrainAxis(int node, int axis, double target) noexcept {
  m_free(axis, node) = 0.0;
  m_target(axis, node) = target;
}

void LatticeSolver::constrainNode(int node, const Eigen::Vector3d& target) noexcept {
  for (int axis = 0; axis < 3; ++axis) constrainAxis(node, axis, target[axis]);
}

void LatticeSolver::freeNode(int node) noexcept {
  if (!m_isHanging.empty() && m_isHanging[node]) return;
  m_free.col(node).setOnes();
}

void LatticeSolver::setCoupling(std::span<const int> nodes, std::span<const double> stiffness) {
  m_couplingNodes.assign(nodes.begin(), nodes.end());
  m_couplingStiffness.assign(stiffness.begin(), stiffness.end());
  m_anchors.resize(3, static_cast<Eigen::Index>(nodes.size()));
  for (size_t c = 0; c < nodes.size(); ++c) m_anchors.col(c) = m_x.col(nodes[c]);
  rebuildDiagonal();
}

void LatticeSolver::rebuildDiagonal() noexcept {
  m_diagK = m_diagRest;
  for (size_t c = 0; c < m_couplingNodes.size(); ++c) {
    m_diagK.col(m_couplingNodes[c]).array() += m_couplingStiffness[c];
  }
  if (m_gripActive) m_grip->addDiagonal(m_diagK, m_gripScale);
  if (m_second != nullptr) m_second->addDiagonal(m_diagK);
  if (m_support != nullptr) m_support->addDiagonal(m_diagK);
  // diag(T^T K T) without the cross terms between a hanging node's masters.
  for (const HangingNode& h : m_hanging) {
    for (int m = 0; m < h.count; ++m) {
      m_diagK.col(h.masters[m]) += h.weights[m] * h.weights[m] * m_diagK.col(h.node);
    }
  }
}

void LatticeSolver::setBonds(const SurfaceBond* grip, const SurfaceBond* support) {
  m_grip = grip != nullptr && !grip->empty() ? grip : nullptr;
  m_support = support != nullptr && !support->empty() ? support : nullptr;
  m_gripActive = m_grip != nullptr;
  m_gripScale = 1.0;
  if (m_grip != nullptr) m_gripCentre = m_grip->referencePoint();
  m_gripRotation.setIdentity();
  setCoupling(std::span<const int>(m_couplingNodes), std::span<const double>(m_couplingStiffness));
}

void LatticeSolver::setGripPose(const Eigen::Vector3d& centre,
                                const Eigen::Matrix3d& rotation) noexcept {
  m_gripCentre = centre;
  m_gripRotation = rotation;
}

Wrench LatticeSolver::gripWrench() const noexcept {
  if (!m_gripActive) return {};
  const Wrench w = m_grip->wrench(m_x, m_gripCentre, m_gripRotation);
  return {m_gripScale * w.force, m_gripScale * w.torque};
}

void LatticeSolver::setSecondGrip(const SurfaceBond* grip) noexcept {
  m_second = grip != nullptr && !grip->empty() ? grip : nullptr;
  if (m_second != nullptr) m_secondCentre = m_second->referencePoint();
  m_secondRotation.setIdentity();
  rebuildDiagonal();
}

void LatticeSolver::setSecondGripPose(const Eigen::Vector3d& centre,
                                      const Eigen::Matrix3d& rotation) noexcept {
  m_secondCentre = centre;
  m_secondRotation = rotation;
}

Wrench LatticeSolver::secondGripWrench() const noexcept {
  if (m_second == nullptr) return {};
  return m_second->wrench(m_x, m_secondCentre, m_secondRotation);
}

void LatticeSolver::setGripScale(double scale) noexcept {
  m_gripScale = scale;
  rebuildDiagonal();
}

void LatticeSolver::clearCoupling() noexcept {
  // Zero stiffness keeps the buffers, so that releasing allocates nothing.
  std::fill(m_couplingStiffness.begin(), m_couplingStiffness.end(), 0.0);
  m_gripActive = false;
  rebuildDiagonal();
}

void LatticeSolver::prolongate(Eigen::Matrix3Xd& a) const noexcept {
  for (const HangingNode& h : m_hanging) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int m = 0; m < h.count; ++m) sum += h.weights[m] * a.col(h.masters[m]);
    a.col(h.node) = sum;
  }
}

void LatticeSolver::restrict(Eigen::Matrix3Xd& a) const noexcept {
  for (const HangingNode& h : m_hanging) {
    for (int m = 0; m < h.count; ++m) a.col(h.masters[m]) += h.weights[m] * a.col(h.node);
    a.col(h.node).setZero();
  }
}

void LatticeSolver::placeConstrained() noexcept {
  const int nodes = nodeCount();
  for (int node = 0; node < nodes; ++node) {
    if (m_isHanging[node]) continue;
    for (int axis = 0; axis < 3; ++axis) {
      if (m_free(axis, node) == 0.0) m_x(axis, node) = m_target(axis, node);
    }
  }
  prolongate(m_x);
}

void LatticeSolver::springLawPass(int springs) noexcept {
  if (m_law == SpringLaw::Hooke) {
    springLaw<SpringLaw::Hooke>(springs, m_dx.data(), m_dy.data(), m_dz.data(), m_stiffness.data(),
                                m_restLength.data(), m_inverseRest.data(), m_nx.data(), m_ny.data(),
                                m_nz.data(), m_tension.data(), m_transverse.data(),
                                m_axialExcess.data(), m_stretchY.data());
  } else {
    springLaw<SpringLaw::Logarithmic>(springs, m_dx.data(), m_dy.data(), m_dz.data(),
                                      m_stiffness.data(), m_restLength.data(), m_inverseRest.data(),
                                      m_nx.data(), m_ny.data(), m_nz.data(), m_tension.data(),
                                      m_transverse.data(), m_axialExcess.data(), m_stretchY.data());
  }
}

void LatticeSolver::springLawFixUp(int springs) noexcept {
  for (int s = 0; s < springs; ++s) {
    if (std::abs(m_stretchY[s]) <= kStretchSeriesBound) continue;
    const SpringLinearisation l = lawLinearisation(m_law, m_dx[s], m_dy[s], m_dz[s], m_stiffness[s],
                                                   m_restLength[s], m_inverseRest[s]);
    store(l, s, m_nx.data(), m_ny.data(), m_nz.data(), m_tension.data(), m_transverse.data(),
          m_axialExcess.data());
  }
}

void LatticeSolver::computeForces() noexcept {
  const int nodes = nodeCount();
  const int springs = static_cast<int>(m_springJ.size());
  // Three passes over the springs: gather x_j - x_i, evaluate the spring law on contiguous
  // arrays (no branch, no call: it vectorises, and the square root and the divisions run
  // several springs at a time), then scatter. Raw restrict pointers: no store aliases a load.
  const double* __restrict x = m_x.data();
  const int* __restrict springI = m_springI.data();
  const int* __restrict springJ = m_springJ.data();
  double* __restrict dx = m_dx.data();
  double* __restrict dy = m_dy.data();
  double* __restrict dz = m_dz.data();
  for (int s = 0; s < springs; ++s) {
    const int i = 3 * springI[s], j = 3 * springJ[s];
    dx[s] = x[j] - x[i];
    dy[s] = x[j + 1] - x[i + 1];
    dz[s] = x[j + 2] - x[i + 2];
  }
  springLawPass(springs);
  if (m_law == SpringLaw::Logarithmic) springLawFixUp(springs);
  Double4* __restrict blocks = m_blocks.data();
  for (int s = 0; s < springs; ++s) blocks[s] = Double4{m_nx[s], m_ny[s], m_nz[s], m_transverse[s]};
  // The scatter on a padded copy of f, as the stiffness product's: t (n, kt) per spring, whose
  // fourth lane is padding.
  const double* __restrict tension = m_tension.data();
  const int* __restrict owner = m_ownerOffsets.data();
  Double4* __restrict out = m_out4.data();
  for (int i = 0; i < nodes; ++i) out[i] = Double4{0.0, 0.0, 0.0, 0.0};
  for (int i = 0; i < nodes; ++i) {
    Double4 fi = out[i];
    for (int s = owner[i]; s < owner[i + 1]; ++s) {
      // The spring pulls i toward j when stretched, and j toward i.
      const Double4 t = tension[s] * blocks[s];
      fi += t;
      out[springJ[s]] -= t;
    }
    out[i] = fi;
  }
  for (int i = 0; i < nodes; ++i) {
    m_f(0, i) = out[i][0];
    m_f(1, i) = out[i][1];
    m_f(2, i) = out[i][2];
  }
  // Volume terms: f_a = -kappa (V - V0) dV/dx_a; their stiffness kappa g g^T (Gauss-Newton,
  // positive semidefinite).
  for (size_t c = 0; c < m_cellKappa.size(); ++c) {
    const double volume = cellVolume(cornersOf(m_x, m_cellNodes[c]), m_cellGradient[c]);
    const double pressure = m_cellKappa[c] * (volume - m_cellRestVolume[c]);
    for (int a = 0; a < 8; ++a) m_f.col(m_cellNodes[c][a]) -= pressure * m_cellGradient[c].col(a);
  }
  for (size_t c = 0; c < m_couplingNodes.size(); ++c) {
    const int node = m_couplingNodes[c];
    m_f.col(node) += m_couplingStiffness[c] * (m_anchors.col(c) - m_x.col(node));
  }
  if (m_gripActive) m_grip->addForces(m_x, m_gripCentre, m_gripRotation, m_f, m_gripScale);
  if (m_second != nullptr) m_second->addForces(m_x, m_secondCentre, m_secondRotation, m_f);
  if (m_support != nullptr) {
    m_support->addForces(m_x, m_support->referencePoint(), Eigen::Matrix3d::Identity(), m_f);
  }
  restrict(m_f);
}

void LatticeSolver::applyStiffness(Eigen::Matrix3Xd& u, Eigen::Matrix3Xd& y) noexcept {
  prolongate(u);
  // The springs' part on padded copies of u and y, (x, y, z, 0) per node: one spring's block
  // product, K_s (u_i - u_j) = kt d + (ka - kt) (n . d) n, is then five vector operations and
  // a sum, where the scalar form took some twenty instructions.
  const int nodes = nodeCount();
  Double4* __restrict in = m_in4.data();
  Double4* __restrict out = m_out4.data();
  for (int i = 0; i < nodes; ++i) {
    in[i] = Double4{u(0, i), u(1, i), u(2, i), 0.0};
    out[i] = Double4{0.0, 0.0, 0.0, 0.0};
  }
  const Double4* __restrict blocks = m_blocks.data();
  const double* __restrict axialExcess = m_axialExcess.data();
  const int* __restrict springJ = m_springJ.data();
  const int* __restrict owner = m_ownerOffsets.data();
  for (int i = 0; i < nodes; ++i) {
    const Double4 ui = in[i];
    Double4 yi = out[i];
    for (int s = owner[i]; s < owner[i + 1]; ++s) {
      const int j = springJ[s];
      const Double4 d = ui - in[j];  // its fourth lane is 0
      const Double4 b = blocks[s];   // (n, kt)
      const Double4 p = d * b;
      const double c = axialExcess[s] * (p[0] + p[1] + p[2]);
      // The fourth lane collects c kt: padding that is never read.
      const Double4 k = b[3] * d + c * b;
      yi += k;
      out[j] -= k;
    }
    out[i] = yi;
  }
  for (int i = 0; i < nodes; ++i) {
    y(0, i) = out[i][0];
    y(1, i) = out[i][1];
    y(2, i) = out[i][2];
  }
  for (size_t c = 0; c < m_cellKappa.size(); ++c) {
    const Eigen::Matrix<double, 3, 8>& g = m_cellGradient[c];
    double gu = 0.0;
    for (int a = 0; a < 8; ++a) gu += g.col(a).dot(u.col(m_cellNodes[c][a]));
    gu *= m_cellKappa[c];
    for (int a = 0; a < 8; ++a) y.col(m_cellNodes[c][a]) += gu * g.col(a);
  }
  for (size_t c = 0; c < m_couplingNodes.size(); ++c) {
    const int node = m_couplingNodes[c];
    y.col(node) += m_couplingStiffness[c] * u.col(node);
  }
  if (m_gripActive) m_grip->addProduct(u, y, m_gripScale);
  if (m_second != nullptr) m_second->addProduct(u, y);
  if (m_support != nullptr) m_support->addProduct(u, y);
  restrict(y);
}

int LatticeSolver::solve(double a, double b, const Eigen::Matrix3Xd& rhs, double floor,
                         double enough, Eigen::Matrix3Xd& u) noexcept {
  const int nodes = nodeCount();
  // The residual starts as the free part of rhs. The prescribed part u_c moves to the
  // right-hand side; the tolerance is relative to what is left, the free system's own
  // right-hand side.
  m_r = m_free.cwiseProduct(rhs);
  bool prescribed = false;
  for (int node = 0; node < nodes; ++node) {
    m_z.col(node) =
        m_isHanging[node]
            ? Eigen::Vector3d::Zero()
            : Eigen::Vector3d(
                  (Eigen::Vector3d::Ones() - m_free.col(node)).cwiseProduct(u.col(node)));
    prescribed = prescribed || !m_z.col(node).isZero(0.0);
  }
  if (prescribed) {
    applyStiffness(m_z, m_q);
    for (int node = 0; node < nodes; ++node) {
      m_r.col(node) -=
          m_free.col(node).cwiseProduct(a * m_mass[node] * m_z.col(node) + b * m_q.col(node));
    }
  }
  const double threshold = std::max(m_settings.cgTolerance * m_r.norm(), std::max(enough, floor));
  // The guess on the free DOFs.
  m_p = m_free.cwiseProduct(u);
  if (!m_p.isZero(0.0)) {
    applyStiffness(m_p, m_q);
    for (int node = 0; node < nodes; ++node) {
      m_r.col(node) -=
          m_free.col(node).cwiseProduct(a * m_mass[node] * m_p.col(node) + b * m_q.col(node));
    }
  }
  for (int node = 0; node < nodes; ++node) {
    m_diagInv.col(node) = m_free.col(node).cwiseQuotient(
        Eigen::Vector3d::Constant(a * m_mass[node]) + b * m_diagK.col(node));
  }
  m_z = m_diagInv.cwiseProduct(m_r);
  m_p = m_z;
  double rz = dot(m_r, m_z);
  int iteration = 0;
  for (; iteration < m_settings.maxCgIterations; ++iteration) {
    const double residual = m_r.norm();
    if (residual <= threshold && (iteration > 0 || residual <= floor)) break;
    applyStiffness(m_p, m_q);
    for (int node = 0; node < nodes; ++node) {
      m_q.col(node) =
          m_free.col(node).cwiseProduct(a * m_mass[node] * m_p.col(node) + b * m_q.col(node));
    }
    const double pq = dot(m_p, m_q);
    if (!(pq > 0.0)) break;
    const double alpha = rz / pq;
    u += alpha * m_free.cwiseProduct(m_p);
    m_r -= alpha * m_q;
    m_z = m_diagInv.cwiseProduct(m_r);
    const double rzNext = dot(m_r, m_z);
    m_p = m_z + (rzNext / rz) * m_p;
    rz = rzNext;
  }
  prolongate(u);
  return iteration;
}

StepReport LatticeSolver::step() noexcept {
  const StepReport report =
      m_settings.integrator == Integrator::ImplicitEuler ? stepImplicit() : stepSymplectic();
  if (!m_x.allFinite() || !m_v.allFinite()) return {StepStatus::NonFinite, report.iterations};
  return report;
}

StepReport LatticeSolver::stepImplicit() noexcept {
  // Backward Euler with forces linearised at x:
  //   (M (1 + dt c) + dt^2 K) v' = M v + dt f(x),   x' = x + dt v'
  // with v' prescribed on constrained DOFs so that they land on their targets.
  const double dt = m_settings.timeStep_s;
  const double c = m_settings.damping_per_s;
  const int nodes = nodeCount();
  // Initial guess: the velocity extrapolated from the last two steps (a hand's motion is
  // smooth at 1 kHz, so this halves CG's starting residual), and the prescribed one on
  // constrained DOFs.
  for (int node = 0; node < nodes; ++node) {
    const Eigen::Vector3d prescribed = (m_target.col(node) - m_x.col(node)) / dt;
    const Eigen::Vector3d guess = 2.0 * m_v.col(node) - m_vPrevious.col(node);
    m_u.col(node) = m_free.col(node).cwiseProduct(guess) +
                    (Eigen::Vector3d::Ones() - m_free.col(node)).cwiseProduct(prescribed);
  }
  prolongate(m_x);
  computeForces();
  for (int node = 0; node < nodes; ++node) {
    m_rhs.col(node) = m_mass[node] * m_v.col(node) + dt * m_f.col(node);
  }
  StepReport report;
  report.iterations = solve(1.0 + dt * c, dt * dt, m_rhs, dt * m_settings.cgForceFloor_mN,
                            dt * m_settings.cgForceTolerance_mN, m_u);
  if (report.iterations >= m_settings.maxCgIterations) report.status = StepStatus::NotConverged;
  m_vPrevious = m_v;
  m_v = m_u;
  m_x += dt * m_v;
  placeConstrained();
  return report;
}

StepReport LatticeSolver::stepSymplectic() noexcept {
  const double dt = m_settings.timeStep_s;
  const double c = m_settings.damping_per_s;
  prolongate(m_x);
  computeForces();
  const int nodes = nodeCount();
  for (int node = 0; node < nodes; ++node) {
    if (m_isHanging[node]) continue;
    for (int axis = 0; axis < 3; ++axis) {
      if (m_free(axis, node) == 0.0) {
        m_v(axis, node) = (m_target(axis, node) - m_x(axis, node)) / dt;
        m_x(axis, node) = m_target(axis, node);
        continue;
      }
      m_v(axis, node) += dt * (m_f(axis, node) / m_mass[node] - c * m_v(axis, node));
      m_x(axis, node) += dt * m_v(axis, node);
    }
  }
  prolongate(m_x);
  prolongate(m_v);
  return {};
}

StepReport LatticeSolver::solveStatic(int maxIterations, double forceTolerance) noexcept {
  StepReport report;
  for (int iteration = 0; iteration < maxIterations; ++iteration) {
    // Put constrained DOFs on their targets, then measure the free residual force.
    placeConstrained();
    computeForces();
    if (m_free.cwiseProduct(m_f).cwiseAbs().maxCoeff() <= forceTolerance) {
      m_v.setZero();
      m_vPrevious.setZero();
      return report;
    }
    // The Newton step (M / tau^2 + K) u = f, with u = 0 on the constrained DOFs.
    m_u.setZero();
    report.iterations +=
        solve(1.0 / (kStaticTau_s * kStaticTau_s), 1.0, m_f, 0.1 * forceTolerance, 0.0, m_u);
    m_x += m_u;
    if (!m_x.allFinite()) return {StepStatus::NonFinite, report.iterations};
  }
  placeConstrained();
  report.status = StepStatus::NotConverged;
  return report;
}

void LatticeSolver::adoptCurrentShape() noexcept {
  const int springs = static_cast<int>(m_springI.size());
  for (int s = 0; s < springs; ++s) {
    m_restLength[s] = (m_x.col(m_springJ[s]) - m_x.col(m_springI[s])).norm();
    m_inverseRest[s] = 1.0 / m_restLength[s];
  }
  for (size_t c = 0; c < m_cellKappa.size(); ++c) {
    m_cellRestVolume[c] = cellVolume(cornersOf(m_x, m_cellNodes[c]));
  }
  m_v.setZero();
  m_vPrevious.setZero();
  m_target = m_x;
}

Eigen::Vector3d LatticeSolver::springForceOn(int node) const noexcept {
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (int k = m_nodeSpringOffsets[node]; k < m_nodeSpringOffsets[node + 1]; ++k) {
    const int s = m_nodeSprings[k];
    const int i = m_springI[s];
    const int j = m_springJ[s];
    const Eigen::Vector3d force =
        springForce(m_law, m_stiffness[s], m_restLength[s], m_x.col(j) - m_x.col(i));
    total += i == node ? force : Eigen::Vector3d(-force);
  }
  return total;
}

void LatticeSolver::springForces(Eigen::Matrix3Xd& out) const noexcept {
  out.setZero(3, nodeCount());
  const int springs = static_cast<int>(m_springI.size());
  for (int s = 0; s < springs; ++s) {
    const Eigen::Vector3d force = springForce(m_law, m_stiffness[s], m_restLength[s],
                                              m_x.col(m_springJ[s]) - m_x.col(m_springI[s]));
    out.col(m_springI[s]) += force;
    out.col(m_springJ[s]) -= force;
  }
}

double LatticeSolver::kineticEnergy() const noexcept {
  double energy = 0.0;
  for (int node = 0; node < nodeCount(); ++node) {
    energy += 0.5 * m_mass[node] * m_v.col(node).squaredNorm();
  }
  return energy;
}

double LatticeSolver::potentialEnergy() const noexcept {
  double energy = 0.0;
  const int springs = static_cast<int>(m_springI.size());
  for (int s = 0; s < springs; ++s) {
    const double length = (m_x.col(m_springJ[s]) - m_x.col(m_springI[s])).norm();
    energy += springEnergy(m_law, m_stiffness[s], m_restLength[s], length);
  }
  for (size_t c = 0; c < m_cellKappa.size(); ++c) {
    const double dv = cellVolume(cornersOf(m_x, m_cellNodes[c])) - m_cellRestVolume[c];
    energy += 0.5 * m_cellKappa[c] * dv * dv;
  }
  for (size_t c = 0; c < m_couplingNodes.size(); ++c) {
    energy += 0.5 * m_couplingStiffness[c] *
              (m_anchors.col(c) - m_x.col(m_couplingNodes[c])).squaredNorm();
  }
  if (m_gripActive) energy += m_grip->energy(m_x, m_gripCentre, m_gripRotation, m_gripScale);
  if (m_second != nullptr) energy += m_second->energy(m_x, m_secondCentre, m_secondRotation);
  if (m_support != nullptr) {
    energy += m_support->energy(m_x, m_support->referencePoint(), Eigen::Matrix3d::Identity());
  }
  return energy;
}

}  // namespace palpa::core
