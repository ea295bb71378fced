#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "palpa/core/grasp.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/haptics/device.h"
#include "palpa/haptics/grasp_builder.h"
#include "palpa/haptics/servo_sample.h"

namespace palpa::haptics {

// What the button does. Whatever the mode, touching the surface without the button probes it.
enum class ToolMode {
  Grasp,  // grasps at the nearest surface point: the stylus then pulls, pushes and twists
  Twist,  // grasps, then only the stylus's orientation moves the grip: the grip point stays
  Probe,  // the button does nothing
};

struct ToolSettings {
  ToolMode mode = ToolMode::Grasp;
  core::GraspSettings grasp;
  bool buildBeside = true;  // build lattices on the builder thread (false: inline, reproducible)
  // A replay's: the update indices (ticks from 0, ascending) on which the recorded session's
  // builds reached the tools (haptics::handoverTicks). When not empty, builds run inline, but
  // each is held until its recorded tick, so that the replay of a live session meets every
  // lattice on the tick the live loop did; buildBeside is then ignored.
  std::vector<std::uint64_t> handoverTicks;
  // Probe: deeper than this the tip meets a wall at wallStiffness instead of more tissue, so
  // that the local lattice is never driven past its own region. <= 0: a quarter of the region.
  double probeMaxDepth_mm = 0.0;
  // Probe, until its lattice is handed over (or if it cannot be built): a penalty of this
  // stiffness along the contact normal. <= 0: 4 E L, what the 4^3 lattice measures on the
  // paper's sphere (1.09 N at 5 mm with E = 5 kPa, L = 10 mm).
  double probeStiffness_mNpmm = 0.0;
  // Probe: Coulomb friction of the probe on the tissue, mu [1]: the contact sticks while the
  // tangential force is at most mu times the normal force, and slides beyond. 0.2 is an
  // assumption: wet tissue on a steel probe, within the 0-0.3 that grasp FEM studies of spleen
  // use (references.md, "Grip, slip and tear"). Infinity: a probe that sticks where it enters.
  double probeFriction = 0.2;
  double wallStiffness_mNpmm = 240.0;       // 60% of a Touch's 0.4 N/mm; the loop caps it likewise
  double wallDamping_mNspmm = 1.0;          // [mN/(mm/s)], against pushing into the wall
  double twistHoldStiffness_mNpmm = 200.0;  // twist: the spring that holds the hand at the grip
  double contactBand_mm = 3.0;              // the inside test runs only this close to the surface
  // The jaws' pinch force once closed [mN]: subjects pulling 5 N pinched 6.8 +- 0.5 N
  // (Westebring-van der Putten et al. 2004). A device's own grip (DeviceState::grip_mN)
  // replaces it.
  double gripForce_mN = 6800.0;
  // A binary button closes (and opens) the jaws over this time [s], the grip ramping with them.
  double gripRamp_s = 0.2;
};

struct ToolOutput {
  core::Wrench wrench;       // on the hand [mN, mN*mm], before safety
  bool fresh = true;         // false when the lattice could not give this tick's wrench
  bool stepped = false;      // the lattice stepped this tick (Grasp::lastStep is this tick's)
  std::uint32_t events = 0;  // ToolEvent bits
  double grip_mN = 0.0;      // the jaws' pinch force this tick
  // A crush's jaw pressure or a tear's strain over its threshold on the tick it happened, else 0.
  double damage = 0.0;
};

// The tools' state machine, one update per servo tick:
//
//   Free --button--> Building --handed over--> Grasping --button up--> Relaxing
//   Free --tip enters the surface--> Probing (penalty, then the lattice once it is handed over)
//   Probing --tip back above the entry point--> Relaxing (Free if it had no lattice)
//   Probing --button--> Grasping, once the grasp's lattice is handed over (probing until then)
//   Relaxing --at rest--> Free (the lattice is dropped);  Relaxing --button or touch--> as Free
//   Building --failed, no surface, or let go--> Free
//
// The probe's proxy is the tip held on the entry side: the push is measured from the contact
// point along the (angle-weighted) normal there, so the tip cannot pop out through the far
// side; past probeMaxDepth_mm a stiff wall takes over from the tissue. The contact is
// one-sided: the tissue never pulls the tool in. With the tissue model's jaw bond the contact
// has Coulomb friction: the footprint bonded about the contact point sticks to the same
// material while the tangential force is within mu N (probeFriction), and beyond it the
// contact point slides on the organ at rest, the footprint embedded afresh there, by what
// brings the tangential force back to mu N: before the step, as far as the tissue's one-step
// answer calls for, and after it, a return mapping of what is left past the cone. The proxy,
// where the bond holds the tissue, stays on the deformed surface. As the contact slides, the
// probe's lattice is built again about it (beside the loop), its grids laid on the old one's
// nodes, and the new lattice takes over the old one's shape and motion, so that the footprint
// stays in the finest cells and the hand feels no step. The paper's coupling grip sticks
// where it entered. update() allocates nothing when the builder works beside the loop (a
// replay's builds, inline, do).
class ToolMachine {
 public:
  ToolMachine(const core::MeshBvh& bvh, const ToolSettings& settings);
  ~ToolMachine();
  ToolMachine(const ToolMachine&) = delete;
  ToolMachine& operator=(const ToolMachine&) = delete;

  ToolOutput update(const DeviceState& state) noexcept;
  // A tick in which this hand's jaws hold the other hand's lattice (ServoLoop): the tools do
  // nothing, but count the tick (a replay's handover ticks are tick indices) and see the
  // button, so that letting go of the shared lattice with the button still down is no press.
  void sitOut(const DeviceState& state) noexcept;

  ToolState state() const noexcept { return m_state; }
  // The lattice being simulated (Grasping, Probing once handed over, Relaxing), else null.
  const core::Grasp* grasp() const noexcept { return m_grasp; }
  // The same, for the servo loop to bring the other hand's jaws into it (core::SecondGrip).
  core::Grasp* grasp() noexcept { return m_grasp; }
  std::uint64_t graspId() const noexcept { return m_grasp != nullptr ? m_graspId : 0; }
  double lastBuild_ms() const noexcept { return m_lastBuild_ms; }
  // The jaws, 0 open to 1 closed (a gripper's reading, or the button's ramp), and their pinch
  // force [mN]: the closure times the set grip (or the device's).
  double jawClosure() const noexcept { return m_closure; }
  double grip_mN() const noexcept { return m_grip_mN; }
  // Where the tool meets the tissue [mm]: the probe's proxy, the jaws' centre as they hold
  // (slip included) while grasping, else the tip.
  const Eigen::Vector3d& proxy() const noexcept { return m_proxy; }
  double probeMaxDepth_mm() const noexcept { return m_maxDepth_mm; }
  double probeStiffness_mNpmm() const noexcept { return m_probeStiffness; }
  // The probe's contact point on the organ at rest [mm] (where it entered, or slid to), and
  // the outward normal there.
  const Eigen::Vector3d& contactPoint() const noexcept { return m_contact; }
  const Eigen::Vector3d& contactNormal() const noexcept { return m_normal; }
  const ToolSettings& settings() const noexcept { return m_settings; }
  GraspBuilder& builder() noexcept { return m_builder; }
  const GraspBuilder& builder() const noexcept { return m_builder; }

 private:
  // Probe: the contact's first lattice; Follow: the sliding probe's lattice rebuilt about
  // where the contact has slid to, taking over the old one's deformation.
  enum class Purpose : std::uint8_t { Grasp, Probe, Follow };

  bool replaying() const noexcept { return !m_settings.handoverTicks.empty(); }
  // Replaying: whether this tick is the next recorded handover.
  bool handoverDue() noexcept;
  // The pending build's result, if it reaches the tools now: from the builder's ring beside
  // the loop, or, replaying, the held inline build on its recorded tick.
  bool handedOver(BuildResult& out) noexcept;
  // gridAnchor: where the lattice's grids are laid (BuildRequest; NaN: at the grasp point).
  void requestBuild(const core::Pose& tip, Purpose purpose, ToolOutput& out,
                    const Eigen::Vector3d& gridAnchor = Eigen::Vector3d::Constant(
                        std::numeric_limits<double>::quiet_NaN())) noexcept;
  void adopt(const BuildResult& result, ToolOutput& out) noexcept;
  void drop() noexcept;
  // Whether the tip entered the surface this tick; if so, the probe contact starts.
  bool touches(const Eigen::Vector3d& tip, ToolOutput& out) noexcept;
  void closeJaws(const DeviceState& state, bool button) noexcept;
  void stepGrasp(const DeviceState& state, ToolOutput& out) noexcept;
  // After a grasp step: crush (once per grasp), tear and the tissue slipping out of the jaws;
  // the last two let go.
  void checkDamage(ToolOutput& out) noexcept;
  void letGo(ToolOutput& out) noexcept;
  void stepProbe(const DeviceState& state, ToolOutput& out) noexcept;
  // The outward normal at a closest point of the organ at rest, or zero where it has none.
  Eigen::Vector3d normalAt(const core::ClosestPoint& closest) const noexcept;
  // The friction cone. Before the step, the slide the tissue's one-step answer to the proxy's
  // move calls for (Grasp::contactStiffness); after it, a return mapping of what the step still
  // left past mu N, `w` becoming the tissue's force once it has slid.
  void predictSlide() noexcept;
  void returnSlide(core::Wrench& w) noexcept;
  // The probe's footprint onto the surface nearest `target`; false where it cannot go.
  bool slideTo(const Eigen::Vector3d& target) noexcept;
  // A sliding probe whose footprint nears the edge of its lattice's finest level asks for a
  // lattice built about the contact; adoptFollow() hands the deformation over to it.
  void followProbe(ToolOutput& out) noexcept;
  void adoptFollow(const BuildResult& result) noexcept;

  const core::MeshBvh& m_bvh;
  ToolSettings m_settings;
  GraspBuilder m_builder;
  Eigen::Matrix3Xd m_vertexNormals;  // 3 x #vertices, angle-weighted, unit
  ToolState m_state = ToolState::Free;
  core::Grasp* m_grasp = nullptr;  // owned; freed through the builder
  std::uint64_t m_graspId = 0;     // of m_grasp
  std::uint64_t m_nextId = 0;
  std::uint64_t m_pendingId = 0;   // 0: no build pending
  std::uint64_t m_updates = 0;     // update() calls so far
  std::uint64_t m_tick = 0;        // this update's index, from 0
  std::size_t m_nextHandover = 0;  // replaying: into settings.handoverTicks
  BuildResult m_held;              // replaying: the pending build, until its tick
  bool m_holding = false;
  Purpose m_pending = Purpose::Grasp;
  core::Pose m_pendingTip;  // the tip when the pending build was asked for
  core::Pose m_gripTip;     // the tip when the current grasp was asked for
  bool m_buttonWas = false;
  bool m_outside = true;  // the tip was outside the organ at the last look
  bool m_outsideKnown = false;
  Eigen::Vector3d m_contact = Eigen::Vector3d::Zero();
  Eigen::Vector3d m_normal = Eigen::Vector3d::UnitZ();  // outward, at the probe's contact
  Eigen::Vector3d m_proxy = Eigen::Vector3d::Zero();
  Eigen::Vector3d m_entryNormal = Eigen::Vector3d::UnitZ();    // where the probe's lattice was cut
  Eigen::Vector3d m_pendingNormal = Eigen::Vector3d::UnitZ();  // the same, for a Follow build
  // A Follow build's grid anchor, and the last one that could not be built (NaN: none).
  Eigen::Vector3d m_pendingAnchor = Eigen::Vector3d::Zero();
  Eigen::Vector3d m_failedAnchor =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  // A Follow build shifts the grids by whole steps of this [mm] (followStep), once the contact
  // is more than half a step from the finest level's centre along an axis.
  double m_followStep_mm = 0.0;
  // Added to the probe's tip in its lattice after a Follow handover, fading [mm] (adoptFollow).
  Eigen::Vector3d m_handoverOffset = Eigen::Vector3d::Zero();
  double m_normalSign = 1.0;  // -1 on an inside-out mesh, whose normals point in
  // The probe's last lattice step: its proxy and the force on the hand (both sides) [mm, mN].
  Eigen::Vector3d m_lastProxy = Eigen::Vector3d::Zero();
  Eigen::Vector3d m_lastForce = Eigen::Vector3d::Zero();
  bool m_lastKnown = false;
  double m_maxDepth_mm = 0.0;
  double m_probeStiffness = 0.0;
  double m_lastBuild_ms = 0.0;
  double m_closure = 0.0;
  double m_grip_mN = 0.0;
  bool m_crushed = false;  // this grasp has crushed the tissue already
};

}  // namespace palpa::haptics
