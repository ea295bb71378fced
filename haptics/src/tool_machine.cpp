#include "palpa/haptics/tool_machine.h"

#include <algorithm>
#include <cmath>

#include "palpa/core/geometry_kernels.h"

namespace palpa::haptics {
namespace {

bool stepped(core::StepStatus s) {
  return s == core::StepStatus::Ok || s == core::StepStatus::NotConverged;
}

// A sliding probe catches up with a quarter of what the last tick was past mu N, per tick:
// at a half it rang and grew on the sphere's sweep (probe_slide_test), at an eighth it fell
// further behind.
constexpr double kSlideGain = 4.0;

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
                                 settings.grasp.lattice.cellSize_mm) {
  // A disc of radius a bonded to a half-space, pushed sideways: 8 G a / (2 - nu) (Mindlin
  // 1949; Johnson, Contact Mechanics, 7.2). The slide's gain: an organ of finite size is
  // softer, so the slide falls short and the next ticks slide on.
  const double nu = settings.grasp.poissonRatio;
  const double G = settings.grasp.youngsModulus_kPa / (2.0 * (1.0 + nu));
  m_tangentialStiffness = 8.0 * G * settings.grasp.jawRadius_mm / (2.0 - nu);
}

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

void ToolMachine::requestBuild(const core::Pose& tip, Purpose purpose, ToolOutput& out) noexcept {
  m_pendingId = ++m_nextId;
  m_pending = purpose;
  m_pendingTip = tip;
  const BuildRequest request{m_pendingId, tip};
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
  if (m_pending == Purpose::Probe) {
    if (result.grasp == nullptr) {
      out.events |= kBuildFailed;  // the penalty goes on carrying the contact
    } else if (m_state != ToolState::Probing) {
      m_builder.retire(result.grasp);  // the contact ended while it was built
    } else {
      m_grasp = result.grasp;
      m_graspId = result.id;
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
    slideProbe();
    core::Pose finger;
    finger.position = m_proxy;
    w = m_grasp->step(finger);
    out.fresh = stepped(m_grasp->lastStepStatus());
    out.stepped = true;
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

void ToolMachine::slideProbe() noexcept {
  if (!m_lastKnown) return;  // nothing measured yet
  // The force if the contact sticks: the last tick's, plus the tissue's answer to the
  // proxy's sideways move since [mN]; the normal force as it was.
  const Eigen::Vector3d& n = m_normal;
  const Eigen::Vector3d move = m_proxy - m_lastProxy;
  const Eigen::Vector3d sideways = move - move.dot(n) * n;
  const double normal_mN = m_lastForce.dot(n);
  const Eigen::Vector3d last = m_lastForce - normal_mN * n;
  const Eigen::Vector3d tangential = last - m_tangentialStiffness * sideways;
  const double limit_mN = m_settings.probeFriction * std::max(0.0, normal_mN);
  const double t_mN = tangential.norm();
  if (!(t_mN > limit_mN)) return;  // inside the cone: it sticks
  // Beyond it the material under the probe moves on, in the direction the tissue is pulled:
  // with the proxy, as far as its move would take the force past mu N, and by a share of
  // what the last tick was past it. A footprint bonded s further on pulls the tissue back by
  // s, but the bond (50 times stiffer than the tissue) is felt at once and the organ's own
  // compliance only over many ticks, so the catching up is spread over several ticks
  // (kSlideGain); all at once it rings and grows.
  const Eigen::Vector3d ahead = -tangential / t_mN;
  const double follow =
      std::min(std::max(0.0, sideways.dot(ahead)), (t_mN - limit_mN) / m_tangentialStiffness);
  const double over = std::max(0.0, last.norm() - limit_mN) / (kSlideGain * m_tangentialStiffness);
  const Eigen::Vector3d s = (follow + over) * ahead;
  const core::ClosestPoint closest = m_bvh.closestPoint(m_contact + s);
  const Eigen::Vector3d normal = m_normalSign * normalAt(closest);
  if (!(normal.norm() > 0.0)) return;
  const Eigen::Matrix3d turn =
      Eigen::Quaterniond::FromTwoVectors(m_entryNormal, normal).toRotationMatrix();
  if (!m_grasp->slideGrip(closest.point, turn)) return;
  m_contact = closest.point;
  m_normal = normal;
}

}  // namespace palpa::haptics
