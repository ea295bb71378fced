#include "palpa/core/grasp.h"

#include <chrono>
#include <cmath>
#include <numbers>

namespace palpa::core {
namespace {

// The unit normal of triangle t, by its winding.
Eigen::Vector3d faceNormal(const TriangleMesh& mesh, int t) {
  const Eigen::Vector3d n =
      (mesh.corner(t, 1) - mesh.corner(t, 0)).cross(mesh.corner(t, 2) - mesh.corner(t, 0));
  return n.normalized();
}

// Relaxed: every node this close to its rest place [mm] and slower than this [mm/s], for this
// many ticks in a row. Not a speed alone: CG's tolerance leaves a stiff organ jittering by
// ~1e-5 mm a tick (the gallbladder's 255 kPa: 3-8e-3 mm/s), and with a 1e-3 mm/s bound it
// relaxed for ever, iterating on the servo thread.
constexpr double kRestOffset_mm = 1e-3;
constexpr double kRestSpeed_mmps = 0.1;
constexpr int kRestTicks = 100;
// And at rest in any case after this many ticks of relaxing (3 s: the damping of 20 1/s alone
// takes motion down by e^-60), so that no lattice iterates on the servo thread for ever.
constexpr int kMaxRelaxTicks = 3000;
// The jaw bond's scale at the end of the release ramp, before it is cleared.
constexpr double kReleaseFloor = 1e-6;

}  // namespace

Grasp::Grasp(const MeshBvh& bvh, const GraspSettings& settings)
    : m_bvh(&bvh), m_settings(settings) {}

LatticeParams latticeParams(const GraspSettings& s) {
  LatticeParams params;
  static_cast<LatticeSettings&>(params) = s.lattice;
  const bool graded = s.lattice.boundary == RegionBoundary::Graded;
  params.cellSize_mm = regionCellSize(s);
  params.cells = graded ? s.gradedCells : s.lattice.cells;
  // Against the cell size given, before a jaw's refinement of level 0.
  params.maxCellSize_mm =
      s.lattice.maxCellSize_mm > 0.0 ? s.lattice.maxCellSize_mm : s.lattice.cellSize_mm;
  params.supported = s.support.below && graded;
  const LatticeMaterial material = latticeMaterialFor(
      s.youngsModulus_kPa, s.poissonRatio, params.cellSize_mm, s.calibration, s.springMix);
  params.springConstant_mNpmm = material.springConstant_mNpmm;
  params.volumeModulus_kPa = material.volumeModulus_kPa;
  params.bodyWeight = material.bodyWeight;
  return params;
}

void applyModel(GraspModel model, double poissonRatio, GraspSettings& s) {
  const bool tissue = model == GraspModel::Tissue;
  s.grip = tissue ? GripMode::Jaw : GripMode::Coupling;
  s.lattice.boundary = tissue ? RegionBoundary::Graded : RegionBoundary::Fixed;
  s.lattice.springLaw = tissue ? SpringLaw::Logarithmic : SpringLaw::Hooke;
  s.springMix = tissue ? SpringMix::Isotropic : SpringMix::Equal;
  s.poissonRatio = tissue ? poissonRatio : 5.0 / 19.0;
}

double regionCellSize(const GraspSettings& s) {
  double size = s.lattice.cellSize_mm;
  if (s.grip == GripMode::Jaw && s.lattice.boundary == RegionBoundary::Graded) {
    while (size > s.jawCellFraction * s.jawRadius_mm * (1.0 + 1e-9)) size *= 0.5;
  }
  return size;
}

int maxLatticeNodes(const GraspSettings& s, const Eigen::AlignedBox3d& bounds) {
  const LatticeParams params = latticeParams(s);
  return maxLatticeNodes(params, bounds);
}

GraspStart Grasp::begin(const Pose& tip, const Eigen::Vector3d* gridAnchor) {
  const auto t0 = std::chrono::steady_clock::now();
  GraspStart start;
  const ClosestPoint closest = m_bvh->closestPoint(tip.position);
  start.distance_mm = closest.distance;
  if (closest.triangle < 0 || !(closest.distance <= m_settings.captureDistance_mm)) {
    start.status = GraspStatus::NoContact;
    return start;
  }
  const LatticeParams params = latticeParams(m_settings);
  Lattice lattice;
  start.build = buildLattice(*m_bvh, gridAnchor != nullptr ? *gridAnchor : closest.point,
                             closest.triangle, params, lattice);
  if (gridAnchor != nullptr && start.build.status == BuildStatus::NoCells) {
    lattice = Lattice();
    start.build = buildLattice(*m_bvh, closest.point, closest.triangle, params, lattice);
  }
  if (start.build.status != BuildStatus::Ok && start.build.status != BuildStatus::WholeObject) {
    start.status = GraspStatus::BuildFailed;
    return start;
  }
  m_lattice = std::move(lattice);
  m_graspPose.position = closest.point;
  m_gripPoint = closest.point;
  m_graspPose.orientation = tip.orientation.normalized();
  m_fingerOrientation = m_graspPose.orientation;
  m_tipStart = tip.position;
  m_solver = std::make_unique<LatticeSolver>(m_lattice, m_settings.solver);
  m_transfer.resize(6, m_lattice.nodeCount());
  m_transferCount.resize(m_lattice.nodeCount());
  auto perArea = [this](int cell) { return bondStiffnessPerArea(cell); };
  const TriangleMesh& mesh = m_bvh->mesh();
  // The support holds a graded lattice; the paper's holds itself at the region's faces.
  if (m_settings.support.below && m_settings.lattice.boundary == RegionBoundary::Graded) {
    const double z = m_settings.support.z_mm;
    Eigen::AlignedBox3d bounds = mesh.bounds();
    bounds.max().z() = std::min(bounds.max().z(), z);
    SurfacePatch patch = surfacePatch(
        mesh, [z](const Eigen::Vector3d& p) { return p.z() <= z; }, bounds, params.cellSize_mm);
    const double correction = m_settings.bondEdgeCorrection;
    if (correction > 0.0) {
      // The support's edge: where the surface crosses the height, sampled densely.
      auto reach = [this, correction](const Eigen::Vector3d& p) {
        Eigen::Vector3d rst;
        const int cell = m_lattice.locate(p, rst);
        return cell < 0 ? 0.0 : correction * m_lattice.cellSize(cell);
      };
      const std::vector<Eigen::Vector3d> edge =
          levelCrossings(mesh, z, 0.125 * correction * params.cellSize_mm);
      erodePatch(patch, edge, reach);
    }
    m_supportBond = SurfaceBond(m_lattice, patch, perArea, closest.point);
  } else {
    m_supportBond = SurfaceBond();
  }
  if (m_settings.grip == GripMode::Jaw) {
    SurfacePatch patch;
    m_gripBond = jawBond(closest.point, params.cellSize_mm, &patch);
    const Eigen::Vector3d p0 = closest.point;
    // A footprint moved (slideGrip) lies in at most one cell per point.
    m_gripBond.reserveCells(static_cast<int>(patch.points.size()));
    m_footprintOffsets.resize(patch.points.size());
    for (size_t p = 0; p < patch.points.size(); ++p) m_footprintOffsets[p] = patch.points[p] - p0;
    m_footprintMoved.resize(patch.points.size());
    m_footprintAreas = patch.areas;
    // Room for a second hand's jaws (joinSecondGrip), the same footprint moved.
    m_gripNormal = faceNormal(mesh, closest.triangle);
    m_secondSlot = SecondGrip();
    m_secondSlot.bond.reserveCells(static_cast<int>(patch.points.size()));
    m_secondPoints.resize(patch.points.size());
    m_second = nullptr;
    m_gripStiffness = m_settings.bondFactor * m_settings.youngsModulus_kPa;
    m_coupling = FingerCoupling();
  } else {
    m_gripBond = SurfaceBond();
    m_solver->constrainNode(m_lattice.operationNode, closest.point);
    m_coupling = FingerCoupling(m_lattice, m_graspPose, m_settings.r0_mm, m_settings.alpha);
    m_solver->setCoupling(m_coupling.nodes(), m_coupling.stiffness());
  }
  m_solver->setBonds(&m_gripBond, &m_supportBond);
  const double reach =
      m_settings.grip == GripMode::Jaw ? 2.0 * m_settings.jawRadius_mm : m_settings.r0_mm;
  m_strainSprings.clear();
  for (size_t s = 0; s < m_lattice.springs.size(); ++s) {
    const Spring& spring = m_lattice.springs[s];
    if ((m_lattice.restPositions.col(spring.i) - closest.point).norm() <= reach &&
        (m_lattice.restPositions.col(spring.j) - closest.point).norm() <= reach) {
      m_strainSprings.push_back(static_cast<int>(s));
    }
  }
  // The jaws close along the stylus's y (the shaft is its z, the hinge its x): the faces
  // pinch a bite of tissue between them, so a pull in their plane, along the shaft (pulling the
  // bite out, as a retraction does) or along the hinge, is held by friction alone, and a pull
  // across the faces by the jaws themselves.
  m_jawNormal = m_graspPose.orientation * Eigen::Vector3d::UnitY();
  m_slip.setZero();
  m_jawCentre = closest.point;
  m_jawTurn.setIdentity();
  m_jawPull_mN = 0.0;
  m_sliding = false;
  m_state = GraspState::Holding;
  if (m_settings.grip == GripMode::Jaw) measureContactStiffness(closest);
  m_lastReport = {};
  start.status = GraspStatus::Started;
  start.build_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return start;
}

void Grasp::measureContactStiffness(const ClosestPoint& closest) noexcept {
  // A micron along the surface, one step, and back to rest: far inside the linear range.
  constexpr double kNudge_mm = 1e-3;
  const Eigen::Vector3d along = faceNormal(m_bvh->mesh(), closest.triangle).unitOrthogonal();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  m_solver->setGripPose(closest.point + kNudge_mm * along, I);
  m_solver->step();
  m_contactStiffness = std::max(0.0, -m_solver->gripWrench().force.dot(along) / kNudge_mm);
  for (int i = 0; i < m_lattice.nodeCount(); ++i) {
    m_solver->setNodeState(i, m_lattice.restPositions.col(i), Eigen::Vector3d::Zero());
  }
  m_solver->setGripPose(closest.point, I);
}

double Grasp::bondStiffnessPerArea(int cell) const {
  return m_settings.bondFactor * m_settings.youngsModulus_kPa / m_lattice.cellSize(cell);
}

SurfaceBond Grasp::jawBond(const Eigen::Vector3d& p0, double cellSize_mm,
                           SurfacePatch* patchOut) const {
  auto perArea = [this](int cell) { return bondStiffnessPerArea(cell); };
  const double a = m_settings.jawRadius_mm - m_settings.bondEdgeCorrection * cellSize_mm;
  const Eigen::AlignedBox3d bounds(p0 - Eigen::Vector3d::Constant(a),
                                   p0 + Eigen::Vector3d::Constant(a));
  const SurfacePatch patch = surfacePatch(
      m_bvh->mesh(), [&](const Eigen::Vector3d& p) { return (p - p0).norm() <= a; }, bounds,
      std::min(0.25 * a, cellSize_mm / 3.0));
  SurfaceBond bond(m_lattice, patch, perArea, p0);
  if (patchOut != nullptr) *patchOut = patch;
  return bond;
}

bool Grasp::joinSecondGrip(const Pose& tip) noexcept {
  if (m_state != GraspState::Holding || m_settings.grip != GripMode::Jaw || m_second != nullptr ||
      m_footprintOffsets.empty() || !tip.position.allFinite() ||
      !tip.orientation.coeffs().allFinite()) {
    return false;
  }
  const ClosestPoint closest = m_bvh->closestPoint(tip.position);
  if (closest.triangle < 0 || !(closest.distance <= m_settings.captureDistance_mm)) return false;
  // The first jaws' footprint was cut with level 0's edge correction; away from the first grip
  // the graded lattice is coarser (the liver's 20 mm), where a bond through a coarse cell acts
  // like a wider footprint (see bondEdgeCorrection): the second hand's grip is stiffer than
  // the same grip taken first.
  const Eigen::Matrix3d turn =
      Eigen::Quaterniond::FromTwoVectors(m_gripNormal, faceNormal(m_bvh->mesh(), closest.triangle))
          .toRotationMatrix();
  for (size_t p = 0; p < m_footprintOffsets.size(); ++p) {
    m_secondPoints[p] = closest.point + turn * m_footprintOffsets[p];
  }
  SurfaceBond& bond = m_secondSlot.bond;
  if (!bond.reembed(m_lattice, m_secondPoints, m_footprintAreas, m_gripStiffness, closest.point)) {
    return false;  // outside this lattice: the hands do not share it
  }
  m_secondSlot.graspPose.position = closest.point;
  m_secondSlot.graspPose.orientation = tip.orientation.normalized();
  m_secondSlot.tipStart = tip.position;
  m_second = &m_secondSlot;
  m_solver->setSecondGrip(&bond);
  return true;
}

void Grasp::leaveSecondGrip() noexcept {
  m_second = nullptr;
  m_solver->setSecondGrip(nullptr);
}

void Grasp::placeSecondGrip(const Pose& tip) noexcept {
  if (m_second == nullptr || !tip.position.allFinite() || !tip.orientation.coeffs().allFinite()) {
    return;  // a bad reading: the second jaws stay where they were
  }
  const Pose& rest = m_second->graspPose;
  const Eigen::Quaterniond turn = tip.orientation * rest.orientation.conjugate();
  m_solver->setSecondGripPose(rest.position + (tip.position - m_second->tipStart),
                              turn.toRotationMatrix());
}

Wrench Grasp::secondGripWrench() const noexcept {
  return m_second != nullptr ? m_solver->secondGripWrench() : Wrench{};
}

Wrench Grasp::supportWrench() const noexcept {
  if (m_supportBond.empty()) return {};
  return m_supportBond.wrench(m_solver->positions(), m_supportBond.referencePoint(),
                              Eigen::Matrix3d::Identity());
}

double Grasp::gripStrain() const noexcept {
  if (m_solver == nullptr) return 0.0;
  const Eigen::Matrix3Xd& x = m_solver->positions();
  double strain = 0.0, length = 0.0;
  for (const int s : m_strainSprings) {
    const Spring& spring = m_lattice.springs[s];
    strain += springElongation(spring.restLength, (x.col(spring.j) - x.col(spring.i)).norm());
    length += spring.restLength;
  }
  return length > 0.0 ? strain / length : 0.0;
}

void Grasp::snapshot(LatticeSnapshot& out) const noexcept {
  const Eigen::Matrix3Xd& x = m_solver->positions();
  if (out.positions.cols() < x.cols()) out.positions.resize(3, x.cols());
  out.positions.leftCols(x.cols()) = x;
  out.nodes = static_cast<int>(x.cols());
  out.fingerRotation = m_fingerOrientation * m_graspPose.orientation.conjugate();
  out.operationNodeHeld = m_state == GraspState::Holding && m_settings.grip == GripMode::Coupling;
}

Pose Grasp::fingerPose(const Pose& tip) const noexcept {
  Pose finger;
  finger.position = m_graspPose.position + (tip.position - m_tipStart);
  finger.orientation = tip.orientation;
  return finger;
}

Wrench Grasp::step(const Pose& tip) noexcept {
  if (m_state == GraspState::Idle) return {};
  if (m_state == GraspState::Relaxing) {
    if (m_releaseTicks > 0) {
      --m_releaseTicks;
      if (m_releaseTicks == 0) {
        m_solver->clearCoupling();
      } else {
        // Geometric, floor^(k / n) at the k-th of n ticks: the bond (gamma E / L per area) is
        // far stiffer than the tissue, so the surface comes free only once the scale nears
        // the tissue's share; a linear ramp would leave it all to the last few ticks.
        const double done = 1.0 - static_cast<double>(m_releaseTicks) / m_releaseRamp;
        m_solver->setGripScale(std::pow(kReleaseFloor, done));
      }
    }
    m_lastReport = m_solver->step();
    const bool still =
        m_solver->velocities().cwiseAbs().maxCoeff() < kRestSpeed_mmps &&
        (m_solver->positions() - m_lattice.restPositions).cwiseAbs().maxCoeff() < kRestOffset_mm;
    m_relaxedTicks = still ? m_relaxedTicks + 1 : 0;
    ++m_relaxingTicks;
    if ((m_releaseTicks == 0 && m_relaxedTicks >= kRestTicks) ||
        m_relaxingTicks >= kMaxRelaxTicks || m_lastReport.status == StepStatus::NonFinite) {
      m_state = GraspState::Idle;
    }
    return {};
  }
  if (!tip.position.allFinite() || !tip.orientation.coeffs().allFinite()) {
    // A bad device reading: keep the lattice as it is and push nothing.
    m_lastReport = {StepStatus::BadInput, 0};
    return {};
  }
  const Pose finger = placeFinger(tip);
  m_lastReport = m_solver->step();
  if (m_lastReport.status == StepStatus::NonFinite) return {};
  if (m_settings.grip == GripMode::Jaw) holdByFriction();
  return wrenchAt(finger);
}

double Grasp::jawPressure_kPa() const noexcept {
  // Over the jaw's face, pi r^2: the bonded patch is cut smaller (bondEdgeCorrection), a
  // stiffness correction that says nothing of the area the jaws press on.
  if (m_gripBond.empty()) return 0.0;
  const double r = m_settings.jawRadius_mm;
  return m_grip_mN / (std::numbers::pi * r * r);
}

void Grasp::holdByFriction() noexcept {
  // A friction element in series with the bond. At the stepped positions the bond's force on
  // the jaws is linear in their centre c, F(c + s) = F(c) - M s, so one step that moves c by
  // (|F_t| - 2 mu F_grip) / M along F_t leaves exactly 2 mu F_grip along the plane.
  m_sliding = false;
  const Eigen::Vector3d force = m_solver->gripWrench().force;
  const Eigen::Vector3d normal = m_jawTurn * m_jawNormal;
  const Eigen::Vector3d along = force - force.dot(normal) * normal;
  m_jawPull_mN = along.norm();
  const double hold = 2.0 * m_settings.jaws.friction() * m_grip_mN;
  const double stiffness = m_gripBond.stiffness();
  if (!(m_jawPull_mN > hold) || !(stiffness > 0.0)) return;
  const Eigen::Vector3d slide = (m_jawPull_mN - hold) / (stiffness * m_jawPull_mN) * along;
  m_slip += slide;
  m_jawCentre += slide;
  m_solver->setGripPose(m_jawCentre, m_jawTurn);
  m_sliding = true;
}

Wrench Grasp::settle(const Pose& tip) noexcept {
  if (m_state != GraspState::Holding) return {};
  const Pose finger = placeFinger(tip);
  m_lastReport = m_solver->solveStatic(100, 1e-9);
  return wrenchAt(finger);
}

Pose Grasp::placeFinger(const Pose& tip) noexcept {
  const Pose finger = fingerPose(tip);
  m_fingerOrientation = finger.orientation;
  if (m_settings.grip == GripMode::Jaw) {
    const Eigen::Quaterniond turn = finger.orientation * m_graspPose.orientation.conjugate();
    m_jawTurn = turn.toRotationMatrix();
    m_jawCentre = finger.position + m_slip;
    m_solver->setGripPose(m_jawCentre, m_jawTurn);
    return finger;
  }
  m_jawCentre = finger.position;
  m_solver->constrainNode(m_lattice.operationNode, finger.position);
  m_coupling.anchors(finger, m_solver->couplingAnchors());
  return finger;
}

Wrench Grasp::wrenchAt(const Pose& finger) const noexcept {
  if (m_settings.grip == GripMode::Jaw) return m_solver->gripWrench();
  return m_coupling.wrench(finger, m_solver->couplingAnchors(), m_solver->positions(),
                           m_solver->springForceOn(m_lattice.operationNode));
}

bool Grasp::slideGrip(const Eigen::Vector3d& point, const Eigen::Matrix3d& turn) noexcept {
  if (m_state != GraspState::Holding || m_settings.grip != GripMode::Jaw ||
      m_footprintOffsets.empty()) {
    return false;
  }
  for (size_t p = 0; p < m_footprintOffsets.size(); ++p) {
    m_footprintMoved[p] = point + turn * m_footprintOffsets[p];
  }
  if (!m_gripBond.reembed(m_lattice, m_footprintMoved, m_footprintAreas, m_gripStiffness, point)) {
    return false;
  }
  m_gripPoint = point;
  // The bond's stiffness moved with it: the preconditioner's diagonal (holding: at scale 1).
  m_solver->setGripScale(1.0);
  return true;
}

void Grasp::takeDeformation(const Grasp& from) noexcept {
  if (m_solver == nullptr || from.m_solver == nullptr) return;
  const Lattice& old = from.m_lattice;
  const Eigen::Matrix3Xd& oldX = from.m_solver->positions();
  const Eigen::Matrix3Xd& oldV = from.m_solver->velocities();
  const int nodes = m_lattice.nodeCount();
  // Rows 0-2 of m_transfer: the displacement [mm]; rows 3-5: the velocity [mm/s].
  for (int i = 0; i < nodes; ++i) {
    Eigen::Vector3d rst;
    const int cell = old.locate(m_lattice.restPositions.col(i), rst);
    m_transferCount[i] = cell < 0 ? 0 : -1;
    if (cell < 0) continue;
    // The trilinear field of the cell's corners at rst.
    m_transfer.col(i).setZero();
    for (int c = 0; c < 8; ++c) {
      const double w = trilinearWeight(c, rst);
      const int n = old.cellNodes[cell][c];
      m_transfer.col(i).head<3>() += w * (oldX.col(n) - old.restPositions.col(n));
      m_transfer.col(i).tail<3>() += w * oldV.col(n);
    }
  }
  // Outside `from`'s cells: rings of neighbours, each from the ring placed before it.
  constexpr int kRings = 4;
  for (int ring = 0; ring < kRings; ++ring) {
    for (int i = 0; i < nodes; ++i) {
      if (m_transferCount[i] >= 0) m_transferCount[i] = 0;
    }
    for (const Spring& s : m_lattice.springs) {
      const bool iPlaced = m_transferCount[s.i] < 0, jPlaced = m_transferCount[s.j] < 0;
      if (iPlaced == jPlaced) continue;
      const int to = iPlaced ? s.j : s.i, by = iPlaced ? s.i : s.j;
      if (m_transferCount[to] == 0) m_transfer.col(to).setZero();
      m_transfer.col(to) += m_transfer.col(by);
      ++m_transferCount[to];
    }
    bool any = false;
    for (int i = 0; i < nodes; ++i) {
      if (m_transferCount[i] <= 0) continue;
      m_transfer.col(i) /= m_transferCount[i];
      any = true;
    }
    // This ring is placed only now, so that it did not feed itself.
    for (int i = 0; i < nodes; ++i) {
      if (m_transferCount[i] > 0) m_transferCount[i] = -1;
    }
    if (!any) break;
  }
  for (int i = 0; i < nodes; ++i) {
    const bool placed = m_transferCount[i] < 0;
    const Eigen::Vector3d d =
        placed ? Eigen::Vector3d(m_transfer.col(i).head<3>()) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d v =
        placed ? Eigen::Vector3d(m_transfer.col(i).tail<3>()) : Eigen::Vector3d::Zero();
    m_solver->setNodeState(i, Eigen::Vector3d(m_lattice.restPositions.col(i) + d), v);
  }
}

void Grasp::release() noexcept {
  if (m_state != GraspState::Holding) return;
  m_releaseRamp =
      static_cast<int>(std::lround(m_settings.releaseRamp_s / m_settings.solver.timeStep_s));
  const bool ramped = m_settings.grip == GripMode::Jaw &&
                      m_settings.release == ReleaseMode::Elastic && m_releaseRamp > 1;
  m_releaseTicks = ramped ? m_releaseRamp : 0;
  if (!ramped) {
    m_solver->clearCoupling();
    if (m_settings.release == ReleaseMode::Plastic) {
      m_solver->adoptCurrentShape();
      m_state = GraspState::Idle;
      return;
    }
    if (m_settings.grip == GripMode::Coupling) m_solver->freeNode(m_lattice.operationNode);
  }
  m_relaxedTicks = 0;
  m_relaxingTicks = 0;
  m_state = GraspState::Relaxing;
}

}  // namespace palpa::core
