#include "palpa/haptics/tool_machine.h"

#include <algorithm>
#include <cmath>

#include "palpa/core/geometry_kernels.h"

namespace palpa::haptics {
namespace {

bool stepped(core::StepStatus s) {
  return s == core::StepStatus::Ok || s == core::StepStatus::NotConverged;
}

// The probe's return mapping after the step: its passes, and the share past mu N it leaves.
constexpr int kSlidePasses = 2;
constexpr double kSlideTolerance = 1e-3;

// A probe lattice's handover offset fades by this per tick: over ~20 ticks (20 ms at 1 kHz),
// some ten of the lattice's own settling times after a handover.
constexpr double kHandoverFade = 0.95;

// A sliding probe's lattice is built again with its grids shifted by whole cells of this size
// [mm]: the largest of its levels' cells that keeps the footprint in the finest level while
// the contact is within half of it (per axis) of the finest level's centre. Every level of
// that size or finer then lies on the old one's nodes, and carries its shape over unchanged.
double followStep(const core::Grasp& grasp) {
  const core::Lattice& lattice = grasp.lattice();
  const double room =
      0.5 * lattice.grid.cells * lattice.grid.cellSize - grasp.settings().jawRadius_mm;
  double step = lattice.grid.cellSize;
  for (const core::LatticeLevel& level : lattice.levels) {
    if (level.grid.cellSize <= room * (1.0 + 1e-9)) step = std::max(step, level.grid.cellSize);
  }
  return step;
}

}  // namespace

ToolMachine::ToolMachine(const core::MeshBvh& bvh, const ToolSettings& settings)
    : m_bvh(bvh),
      m_settings(settings),
      m_builder(bvh, settings.grasp, settings.buildBeside && settings.handoverTicks.empty()),
      m_vertexNormals(core::angleWeightedNormals(bvh.mesh())),
      m_maxDepth_mm(settings.probeMaxDepth_mm > 0.0
                        ? settings.probeMaxDepth_mm
                        : 0.25 * settings.grasp.lattice.cells * settings.grasp.lattice.cellSize_mm),
      m_probeStiffness(settings.probeStiffness_mNpmm > 0.0
                           ? settings.probeStiffness_mNpmm
                           : 4.0 * settings.grasp.youngsModulus_kPa *
                                 settings.grasp.lattice.cellSize_mm) {}

ToolMachine::~ToolMachine() {
  drop();
  if (m_holding) m_builder.retire(m_held.grasp);
}

ToolOutput ToolMachine::update(const DeviceState& state) noexcept {
  ToolOutput out;
  m_tick = m_updates++;
  const core::Pose& tip = state.pose;
  if (!tip.position.allFinite() || !tip.orientation.coeffs().allFinite()) {
    // Nothing to act on: the lattice waits, safety renders zero, and the button's edge waits
    // for the next good reading.
    out.fresh = false;
    return out;
  }
  const bool button = state.grasp() && m_settings.mode != ToolMode::Probe;
  const bool pressed = button && !m_buttonWas;
  m_buttonWas = button;
  closeJaws(state, button);
  out.grip_mN = m_grip_mN;

  BuildResult result;
  if (handedOver(result)) {
    if (result.id == m_pendingId) {
      adopt(result, out);
    } else {
      m_builder.retire(result.grasp);
    }
  }
  switch (m_state) {
    case ToolState::Building:
      break;
    case ToolState::Grasping:
      if (!button) letGo(out);
      break;
    case ToolState::Probing:
      // Grasp from a probe: it probes on until the grasp's lattice is handed over.
      if (pressed) requestBuild(tip, Purpose::Grasp, out);
      break;
    case ToolState::Free:
    case ToolState::Relaxing:
      if (pressed) {
        drop();
        m_state = ToolState::Building;
        requestBuild(tip, Purpose::Grasp, out);
      } else {
        touches(tip.position, out);
      }
      break;
  }
  if (m_state == ToolState::Grasping) stepGrasp(state, out);
  if (m_state == ToolState::Probing) stepProbe(state, out);
  // A grasp that tore or slipped out this tick has stepped already; it relaxes from the next.
  if (m_state == ToolState::Relaxing && !out.stepped) {
    m_grasp->step(tip);
    out.stepped = true;
    if (m_grasp->state() == core::GraspState::Idle) {
      drop();
      out.events |= kLatticeDropped;
      m_state = ToolState::Free;
    }
  }
  // A tear or slip lets go on its own tick: where it happened is still the jaws', not the tip.
  const bool letGoNow = (out.events & (kTorn | kSlipped)) != 0 && m_grasp != nullptr;
  if (m_state == ToolState::Grasping || letGoNow) {
    m_proxy = m_grasp->jawCentre();
  } else if (m_state != ToolState::Probing) {
    m_proxy = tip.position;
  }
  return out;
}

void ToolMachine::sitOut(const DeviceState& state) noexcept {
  m_tick = m_updates++;
  if (!state.pose.position.allFinite() || !state.pose.orientation.coeffs().allFinite()) return;
  m_buttonWas = state.grasp() && m_settings.mode != ToolMode::Probe;
}

void ToolMachine::closeJaws(const DeviceState& state, bool button) noexcept {
  if (std::isfinite(state.gripper)) {
    m_closure = std::clamp(state.gripper, 0.0, 1.0);
  } else {
    const double ramp = m_settings.gripRamp_s;
    const double by = ramp > 0.0 ? m_settings.grasp.solver.timeStep_s / ramp : 1.0;
    m_closure = button ? std::min(1.0, m_closure + by) : std::max(0.0, m_closure - by);
  }
  const double set =
      std::isfinite(state.grip_mN) ? std::max(0.0, state.grip_mN) : m_settings.gripForce_mN;
  m_grip_mN = m_closure * set;
}

void ToolMachine::letGo(ToolOutput& out) noexcept {
  m_grasp->release();
  out.events |= kGraspEnded;
  m_state = ToolState::Relaxing;
  m_outsideKnown = false;
}

void ToolMachine::checkDamage(ToolOutput& out) noexcept {
  const core::JawSettings& jaws = m_settings.grasp.jaws;
  const double pressure = m_grasp->jawPressure_kPa();
  if (!m_crushed && jaws.crush_kPa > 0.0 && pressure > jaws.crush_kPa) {
    m_crushed = true;
    out.events |= kCrushed;
    out.damage = pressure / jaws.crush_kPa;
  }
  const double strain = m_grasp->gripStrain();
  if (jaws.tearStrain > 0.0 && strain > jaws.tearStrain) {
    out.events |= kTorn;
    out.damage = std::max(out.damage, strain / jaws.tearStrain);
  } else if (m_grasp->tissueLeft()) {
    out.events |= kSlipped;
  } else {
    return;
  }
  // Torn or slipped out: the jaws hold nothing, and the lattice relaxes.
  letGo(out);
  out.wrench = core::Wrench{};
}

bool ToolMachine::touches(const Eigen::Vector3d& tip, ToolOutput& out) noexcept {
  const core::ClosestPoint closest = m_bvh.closestPoint(tip);
  if (m_outsideKnown && !(closest.distance < m_settings.contactBand_mm)) return false;
  // |w|: an inside-out mesh has w = -1 inside, and its normals point in.
  const double w = m_bvh.windingNumber(tip);
  const bool inside = std::abs(w) > 0.5;
  const bool entered = m_outsideKnown && m_outside && inside;
  m_outside = !inside;
  m_outsideKnown = true;
  if (!entered || closest.triangle < 0) return false;
  const Eigen::Vector3d n = normalAt(closest);
  if (!(n.norm() > 0.0)) return false;
  m_normalSign = w < 0.0 ? -1.0 : 1.0;
  m_normal = m_normalSign * n;
  m_entryNormal = m_normal;
  m_lastKnown = false;
  m_handoverOffset.setZero();
  m_failedAnchor.setConstant(std::numeric_limits<double>::quiet_NaN());
  m_contact = closest.point;
  drop();  // a relaxing lattice gives way
  m_state = ToolState::Probing;
  out.events |= kContactStarted;
  core::Pose contact;
  contact.position = closest.point;
  requestBuild(contact, Purpose::Probe, out);
  return true;
}

Eigen::Vector3d ToolMachine::normalAt(const core::ClosestPoint& closest) const noexcept {
  // Blended from the angle-weighted vertex normals: defined on edges and at vertices too,
  // where a face normal would depend on which face was found.
  if (closest.triangle < 0) return Eigen::Vector3d::Zero();
  const core::TriangleMesh& mesh = m_bvh.mesh();
  const int t = closest.triangle;
  const Eigen::Vector3d uvw =
      core::barycentric(closest.point, mesh.corner(t, 0), mesh.corner(t, 1), mesh.corner(t, 2));
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (int c = 0; c < 3; ++c) n += uvw[c] * m_vertexNormals.col(mesh.triangles()(c, t));
  const double length = n.norm();
  return length > 0.0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
}

bool ToolMachine::handoverDue() noexcept {
  const std::vector<std::uint64_t>& ticks = m_settings.handoverTicks;
  // Handovers this replay did not meet (its inputs diverged from the recording's) are passed.
  while (m_nextHandover < ticks.size() && ticks[m_nextHandover] < m_tick) ++m_nextHandover;
  return m_nextHandover < ticks.size() && ticks[m_nextHandover] == m_tick;
}

bool ToolMachine::handedOver(BuildResult& out) noexcept {
  if (m_pendingId == 0) return false;
  if (!replaying()) return m_builder.beside() && m_builder.take(out);
  if (!m_holding || !handoverDue()) return false;
  out = m_held;
  m_holding = false;
  return true;
}

void ToolMachine::requestBuild(const core::Pose& tip, Purpose purpose, ToolOutput& out,
                               const Eigen::Vector3d& gridAnchor) noexcept {
  m_pendingId = ++m_nextId;
  m_pending = purpose;
  m_pendingTip = tip;
  const BuildRequest request{m_pendingId, tip, gridAnchor};
  if (m_builder.beside()) {
    if (!m_builder.request(request)) {
      BuildResult failed;
      failed.status = core::GraspStatus::BuildFailed;
      adopt(failed, out);
    }
    return;
  }
  BuildResult result;
  try {
    result = m_builder.buildNow(request);
  } catch (...) {
    result = BuildResult{};
    result.status = core::GraspStatus::BuildFailed;
  }
  if (replaying()) {
    // A build still held was superseded by this one: beside the loop it would have been
    // taken and retired unseen.
    if (m_holding) m_builder.retire(m_held.grasp);
    m_holding = !handoverDue();
    if (m_holding) {
      m_held = result;
      return;
    }
  }
  adopt(result, out);
}

void ToolMachine::adopt(const BuildResult& result, ToolOutput& out) noexcept {
  m_pendingId = 0;
  out.events |= kBuildHandedOver;
  if (replaying()) ++m_nextHandover;  // this tick's handover is spent
  m_lastBuild_ms = result.build_ms;
  if (m_pending == Purpose::Follow) {
    adoptFollow(result);
    return;
  }
  if (m_pending == Purpose::Probe) {
    if (result.grasp == nullptr) {
      out.events |= kBuildFailed;  // the penalty goes on carrying the contact
    } else if (m_state != ToolState::Probing) {
      m_builder.retire(result.grasp);  // the contact ended while it was built
    } else {
      m_grasp = result.grasp;
      m_graspId = result.id;
      m_followStep_mm = followStep(*m_grasp);
    }
    return;
  }
  if (result.grasp == nullptr) {
    const bool missed = result.status == core::GraspStatus::NoContact;
    out.events |= missed ? kGraspMissed : kBuildFailed;
    if (m_state == ToolState::Building) m_state = ToolState::Free;
    return;
  }
  if (!m_buttonWas) {  // let go while it was being built
    m_builder.retire(result.grasp);
    if (m_state == ToolState::Building) m_state = ToolState::Free;
    return;
  }
  if (m_state == ToolState::Probing) out.events |= kContactEnded;
  drop();
  m_grasp = result.grasp;
  m_graspId = result.id;
  m_gripTip = m_pendingTip;
  m_crushed = false;
  out.events |= kGraspStarted;
  m_state = ToolState::Grasping;
}

void ToolMachine::drop() noexcept {
  if (m_grasp == nullptr) return;
  m_builder.retire(m_grasp);
  m_grasp = nullptr;
}

void ToolMachine::stepGrasp(const DeviceState& state, ToolOutput& out) noexcept {
  m_grasp->setGrip(m_grip_mN);
  if (m_settings.mode != ToolMode::Twist) {
    out.wrench = m_grasp->step(state.pose);
    out.fresh = stepped(m_grasp->lastStepStatus());
    out.stepped = true;
    checkDamage(out);
    return;
  }
  // Twist: the grip point stays where it was taken and the orientation alone turns the
  // anchors; the hand feels the twist's torque and a spring holding it at the grip.
  core::Pose tip = state.pose;
  tip.position = m_gripTip.position;
  out.wrench.torque = m_grasp->step(tip).torque;
  out.stepped = true;
  out.wrench.force =
      m_settings.twistHoldStiffness_mNpmm * (m_gripTip.position - state.pose.position);
  out.fresh = stepped(m_grasp->lastStepStatus());
  checkDamage(out);
}

void ToolMachine::stepProbe(const DeviceState& state, ToolOutput& out) noexcept {
  const Eigen::Vector3d& x = state.pose.position;
  const double depth = -(x - m_contact).dot(m_normal);  // [mm] into the tissue
  if (depth < 0.0) {
    // Back above the entry point: the contact ends, and the tip is known to be outside.
    if (m_grasp != nullptr) {
      m_grasp->release();
      m_state = ToolState::Relaxing;
    } else {
      m_state = ToolState::Free;
    }
    out.events |= kContactEnded;
    out.wrench = core::Wrench{};
    m_outside = true;
    m_outsideKnown = true;
    return;
  }
  // The proxy: the tip, but no deeper than the lattice can take.
  const double excess = std::max(0.0, depth - m_maxDepth_mm);
  m_proxy = x + excess * m_normal;
  core::Wrench w;
  if (m_grasp != nullptr) {
    predictSlide();
    followProbe(out);
    core::Pose finger;
    finger.position = m_proxy + m_handoverOffset;
    m_handoverOffset *= kHandoverFade;
    w = m_grasp->step(finger);
    out.fresh = stepped(m_grasp->lastStepStatus());
    out.stepped = true;
    if (out.fresh) returnSlide(w);
    m_lastProxy = m_proxy;
    m_lastForce = w.force;
    m_lastKnown = out.fresh;
    // One-sided: where the lattice lags behind a retracting tip, it does not pull it in.
    const double normal = w.force.dot(m_normal);
    if (normal < 0.0) w.force -= normal * m_normal;
  } else {
    w.force = m_probeStiffness * (depth - excess) * m_normal;
  }
  const double inward_mmps = std::max(0.0, -state.velocity_mmps.dot(m_normal));
  if (excess > 0.0) {
    w.force +=
        (m_settings.wallStiffness_mNpmm * excess + m_settings.wallDamping_mNspmm * inward_mmps) *
        m_normal;
  }
  out.wrench = w;
}

bool ToolMachine::slideTo(const Eigen::Vector3d& target) noexcept {
  const core::ClosestPoint closest = m_bvh.closestPoint(target);
  const Eigen::Vector3d normal = m_normalSign * normalAt(closest);
  if (!(normal.norm() > 0.0)) return false;
  const Eigen::Matrix3d turn =
      Eigen::Quaterniond::FromTwoVectors(m_entryNormal, normal).toRotationMatrix();
  if (!m_grasp->slideGrip(closest.point, turn)) return false;
  m_contact = closest.point;
  m_normal = normal;
  return true;
}

void ToolMachine::predictSlide() noexcept {
  const double K = m_grasp->contactStiffness();
  if (!m_lastKnown || !(K > 0.0)) return;
  // The force if the contact sticks: the last tick's, plus the contact's answer to the
  // proxy's sideways move since, at its one-step stiffness [mN]; the normal force as it was.
  const Eigen::Vector3d& n = m_normal;
  const Eigen::Vector3d move = m_proxy - m_lastProxy;
  const double normal_mN = m_lastForce.dot(n);
  const Eigen::Vector3d tangential = (m_lastForce - normal_mN * n) - K * (move - move.dot(n) * n);
  const double limit_mN = m_settings.probeFriction * std::max(0.0, normal_mN);
  const double t_mN = tangential.norm();
  if (!(t_mN > limit_mN)) return;  // inside the cone: it sticks
  // Beyond it the material under the probe moves on, in the direction the tissue is pulled, as
  // far as the step will answer with mu N.
  slideTo(m_contact - ((t_mN - limit_mN) / (1.0 * K * t_mN)) * tangential);
}

void ToolMachine::returnSlide(core::Wrench& w) noexcept {
  // The nodes held where the step left them, sliding the footprint by s moves its embedded
  // points by (grad x) s ~ s and leaves the jaw's targets, so the bond's force on the tip falls
  // by M s (M = sum h_p, the bond's stiffness). The force is evaluated afresh after each pass;
  // the second takes up what the surface's curvature and the cells' embedding changed.
  const double M = m_grasp->gripBond().stiffness();
  if (!(M > 0.0)) return;
  for (int pass = 0; pass < kSlidePasses; ++pass) {
    const Eigen::Vector3d& n = m_normal;
    const double normal_mN = w.force.dot(n);
    const Eigen::Vector3d tangential = w.force - normal_mN * n;
    const double limit_mN = m_settings.probeFriction * std::max(0.0, normal_mN);
    const double t_mN = tangential.norm();
    if (!(t_mN > limit_mN * (1.0 + kSlideTolerance))) return;
    if (!slideTo(m_contact - ((t_mN - limit_mN) / (M * t_mN)) * tangential)) return;
    w = m_grasp->gripWrench();
  }
}

void ToolMachine::followProbe(ToolOutput& out) noexcept {
  if (m_pendingId != 0 || m_grasp->settings().grip != core::GripMode::Jaw) return;
  const Eigen::Vector3d anchor = m_grasp->gridAnchor();
  const Eigen::Vector3d cells = ((m_contact - anchor) / m_followStep_mm).array().round();
  if (cells.isZero()) return;  // within half a step of the finest level's centre
  const Eigen::Vector3d target = anchor + m_followStep_mm * cells;
  if (target == m_failedAnchor) return;  // that one could not be built: wait for the next
  m_pendingNormal = m_normal;
  m_pendingAnchor = target;
  core::Pose contact;
  contact.position = m_contact;
  requestBuild(contact, Purpose::Follow, out, target);
}

void ToolMachine::adoptFollow(const BuildResult& result) noexcept {
  if (result.grasp == nullptr) {
    // The old lattice carries on; the next ask waits until the contact is nearer another step.
    m_failedAnchor = m_pendingAnchor;
    return;
  }
  if (m_state != ToolState::Probing || m_grasp == nullptr) {
    m_builder.retire(result.grasp);
    return;
  }
  core::Grasp* next = result.grasp;
  next->takeDeformation(*m_grasp);
  // The contact went on sliding while the lattice was built: its footprint goes where the
  // contact is now.
  const Eigen::Matrix3d turn =
      Eigen::Quaterniond::FromTwoVectors(m_pendingNormal, m_normal).toRotationMatrix();
  if (!m_contact.isApprox(next->gripPoint())) next->slideGrip(m_contact, turn);
  // Where the old cells' nodes are not the new ones' (the coarsest levels), the new cells
  // resample the tissue's shape, and the bond, some 50 times stiffer than the tissue, turns
  // the microns that moves the footprint into a jolt. The probe's tip in the new lattice is
  // offset so that the old lattice's force on it carries on, F(c + delta) = F(c) - M delta,
  // and the offset fades as the new lattice settles.
  const core::SurfaceBond& bond = next->gripBond();
  if (m_lastKnown && bond.stiffness() > 0.0) {
    const Eigen::Vector3d c = m_lastProxy + m_handoverOffset;
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    const Eigen::Vector3d now = bond.wrench(next->solver().positions(), c, I).force;
    const Eigen::Vector3d was =
        m_grasp->gripBond().wrench(m_grasp->solver().positions(), c, I).force;
    m_handoverOffset += (now - was) / bond.stiffness();
  }
  drop();
  m_grasp = next;
  m_graspId = result.id;
  m_entryNormal = m_pendingNormal;
  m_followStep_mm = followStep(*m_grasp);
}

}  // namespace palpa::haptics
