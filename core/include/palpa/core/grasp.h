#pragma once

#include <limits>
#include <memory>
#include <optional>

#include "palpa/core/calibration.h"
#include "palpa/core/finger_coupling.h"
#include "palpa/core/lattice_builder.h"
#include "palpa/core/lattice_snapshot.h"
#include "palpa/core/lattice_solver.h"
#include "palpa/core/pose.h"
#include "palpa/core/surface_bond.h"

namespace palpa::core {

enum class ReleaseMode {
  Elastic,  // the lattice relaxes back to rest (tissue; the default)
  Plastic,  // the deformation is kept (the paper's modelling mode)
};

// How the instrument holds the tissue.
enum class GripMode {
  // The paper's eq. (2): the operation node follows the finger, and coupling springs h(r)
  // tie the nodes within r0 to it.
  Coupling,
  // The jaws' footprint, the surface within the jaw radius of the grasp point, bonded to the
  // jaws through the cells it lies in (SurfaceBond), so that a footprint smaller than a cell
  // still acts where it is and with its own size.
  Jaw,
};

// How the organ is held in the scene: its surface at or below a height [mm] glued (bonded to
// rest through the cells it lies in), or nothing but the region's fixed faces.
struct Support {
  bool below = false;
  double z_mm = 0.0;
};

// The jaws' faces: smooth, or profiled (teeth), which hold far better.
enum class JawSurface { Profiled, Smooth };

// How the jaws hold and when the tissue fails under them (the organ catalog's "jaws"; the
// sources are in references.md, "Grip, slip and tear").
struct JawSettings {
  JawSurface surface = JawSurface::Profiled;
  // Jaws on tissue, mu: two jaws hold a pull along the jaw plane up to 2 mu F_grip. At 5 N pull
  // on pig caecum smooth jaws needed a 22 N pinch and profiled ones 3 N (Heijnsdijk et al.
  // 2004): 0.11 and 0.8.
  double smoothFriction = 0.11;
  double profiledFriction = 0.8;
  // Jaw pressure (grip over the footprint's area) that crushes [kPa]: the low end of the
  // 210-650 kPa tip pressures that damaged rabbit liver (Cartmill et al. 1999).
  double crush_kPa = 210.0;
  // Strain at the grip (Grasp::gripStrain) that tears: liver capsule's ultimate local strain,
  // 47 +- 29% (Brunon et al. 2010), at its mean plus one deviation, which about 5 in 6
  // capsules hold: a careful liver retract reaches 48% at the grip, a rough one 120%.
  double tearStrain = 0.76;

  double friction() const noexcept {
    return surface == JawSurface::Smooth ? smoothFriction : profiledFriction;
  }
};

struct GraspSettings {
  double captureDistance_mm = 5.0;  // the tip must be this close to the surface to grasp
  // The lattice as given: cellSize_mm is the catalog's cell (a graded jaw grasp refines level 0
  // below it, regionCellSize), cells the Fixed region's n (gradedCells the Graded one's), and
  // maxCellSize_mm of 0 keeps the coarsest cells at cellSize_mm, so that the organ is carried
  // at the catalog's cell size at least. Its material comes from the tissue's fields below.
  LatticeSettings lattice;
  double youngsModulus_kPa = 5.0;  // liver, references.md
  // Poisson's ratio; the springs' own 5/19 needs no volume term (the paper's lattice).
  double poissonRatio = 5.0 / 19.0;
  Calibration calibration = Calibration::Lattice;
  SpringMix springMix = SpringMix::Equal;  // the tissue model's is Isotropic
  GripMode grip = GripMode::Coupling;
  double r0_mm = 15.0;        // Coupling: the finger's reach; the paper uses 10 and 30 (Fig. 11)
  double alpha = 1.0;         // Coupling: [kg/(s^2 mm^3)], paper eq. (2)
  double jawRadius_mm = 5.0;  // Jaw: the footprint's radius, a laparoscopic grasper's
  // Jaw and support bonds: stiffness per area gamma E / L_cell [mN/mm^3], so that the bond
  // is gamma times stiffer than the cell it acts on.
  double bondFactor = 50.0;
  // Graded with a jaw: level 0's cells are halved until they are at most this fraction of
  // the jaw radius, so that the footprint spans cells.
  double jawCellFraction = 0.5;
  int gradedCells = 8;  // Graded: level 0's n (a multiple of 4), instead of lattice.cells
  // A bond through a cell holds all of it, so a bonded patch acts like one about half a cell
  // wider at its edge: the jaw's footprint is bonded within jawRadius - this x L, and the
  // support eroded by this x L_cell from its edge (0: as given).
  // 0.5 measured against the bonded punch and the FEM reference (palpa bench fem_accuracy).
  double bondEdgeCorrection = 0.5;
  Support support;
  ReleaseMode release = ReleaseMode::Elastic;
  // Jaw grip, elastic release: the jaws let go over this time [s], their bond's stiffness
  // falling geometrically to 1e-6 of itself and then cleared, as real jaws open over
  // 0.1-0.3 s; 0 lets go in one tick. An instant release of a stiff organ's pull is a shock
  // that CG needs 60-80 iterations a tick to follow (the gallbladder's 38 N).
  double releaseRamp_s = 0.1;
  JawSettings jaws;
  SolverSettings solver;
};

// The two models a grasp can run.
enum class GraspModel {
  // The paper's method as published: the finger's coupling springs (eq. 2), the region's
  // faces fixed, Hooke springs, the lattice's own Poisson ratio 5/19. Kept to measure against.
  Paper,
  // The corrected model, checked against the FEM reference (palpa bench fem_accuracy): the
  // jaws' footprint bonded through the cells, a graded lattice out to the organ's support,
  // logarithmic springs and a volume term for tissue's Poisson ratio. The default.
  Tissue,
};

// Tissue's Poisson ratio where the organ gives none: soft organs are nearly incompressible,
// 0.45-0.49 (method/references.md).
constexpr double kTissuePoissonRatio = 0.45;

// Sets the grip, boundary, spring law and Poisson ratio of `model`; poissonRatio applies to
// the tissue model only (the paper's lattice is locked at 5/19).
void applyModel(GraspModel model, double poissonRatio, GraspSettings& settings);

// The level-0 cell edge [mm] these settings build.
double regionCellSize(const GraspSettings& settings);
// The lattice these settings build: sizes, material (k and lambda'), boundary.
LatticeParams latticeParams(const GraspSettings& settings);
// An upper bound on the nodes of any lattice these settings build on an object within
// `bounds`.
int maxLatticeNodes(const GraspSettings& settings, const Eigen::AlignedBox3d& bounds);

enum class GraspStatus {
  Started,
  NoContact,    // no surface within the capture distance: the grasp does nothing
  BuildFailed,  // the region held no usable lattice
};

enum class GraspState { Idle, Holding, Relaxing };

struct GraspStart {
  GraspStatus status = GraspStatus::NoContact;
  double distance_mm = 0.0;  // from the tip to the closest surface point
  BuildReport build;
  double build_ms = 0.0;  // nearest point, walk, cells, springs, solver set-up
};

// A second hand's jaws on a grasp's lattice (two hands on one organ): their footprint bonded
// through the same cells as the first hand's, so that both act in one solve and each hand
// feels what the other does to the tissue. The finger pose at time t is
// (p0 + tip(t) - tip0, q(t)), as the first hand's.
struct SecondGrip {
  SurfaceBond bond;
  Pose graspPose;  // (p0, q0)
  Eigen::Vector3d tipStart = Eigen::Vector3d::Zero();
};

// The local model of one grasp: built at begin(), stepped at haptic rate, relaxed or frozen
// at release(). The finger pose at time t is (p0 + tip(t) - tip0, q(t)), where p0 is the
// operation point: the finger keeps its grip where it first touched.
class Grasp {
 public:
  Grasp(const MeshBvh& bvh, const GraspSettings& settings);

  // Set-up, allocates: finds the operation point and builds the lattice and solver. The
  // lattice's grids are laid with a node at `gridAnchor` on every level (null: at the
  // operation point), so that a lattice built again elsewhere on the same anchors' spacing
  // has its nodes where the first one's were (a sliding probe's, ToolMachine); where no cell
  // holds the anchor the grids are laid at the operation point after all.
  GraspStart begin(const Pose& tip, const Eigen::Vector3d* gridAnchor = nullptr);
  // Where begin() laid the grids: a node of every level [mm].
  Eigen::Vector3d gridAnchor() const noexcept {
    return m_lattice.grid.origin +
           m_lattice.grid.cellSize * m_lattice.grid.operationNode.cast<double>();
  }
  // One haptic tick: moves the finger, steps the lattice, returns the wrench on the hand.
  // While relaxing after an elastic release it steps on and returns zero.
  Wrench step(const Pose& tip) noexcept;
  // Moves the finger and solves for the static equilibrium there instead of stepping: the
  // reference that a held finger's force converges to.
  Wrench settle(const Pose& tip) noexcept;
  void release() noexcept;
  // A sliding probe (Jaw grip, holding): the footprint moves on the organ at rest, so that
  // the contact's material point changes. The footprint as begin() cut it about the grasp
  // point p0, turned by `turn` (the rest normal at p0 onto the one at `point`) and carried to
  // `point`, is embedded afresh; the finger goes on where the tip puts it. Allocation-free;
  // false (and the footprint as it was) when not holding a jaw's bond, or when none of the
  // moved footprint lies in the lattice.
  bool slideGrip(const Eigen::Vector3d& point, const Eigen::Matrix3d& turn) noexcept;
  // Jaw grip: the jaws' stiffness against a sideways move over one step from rest [mN/mm], the
  // bond in series with the tissue near it as the solver answers within a tick (begin()
  // measures it): what a sliding probe's next tick will feel of its move (ToolMachine).
  double contactStiffness() const noexcept { return m_contactStiffness; }
  // The jaws' wrench on the hand [mN, mN*mm] at the lattice's current positions: after a
  // slideGrip(), the moved footprint's (Jaw grip; zero otherwise).
  Wrench gripWrench() const noexcept {
    return m_solver != nullptr ? m_solver->gripWrench() : Wrench{};
  }
  // The footprint's centre on the organ at rest: the grasp point, or where slideGrip moved it.
  const Eigen::Vector3d& gripPoint() const noexcept { return m_gripPoint; }
  // A sliding probe's lattice rebuilt further along (the same organ, a freshly begun grasp):
  // this lattice takes the deformation `from` holds, so that the tissue the probe has pushed
  // and dragged stays so. A node whose rest position lies in one of `from`'s cells moves as
  // that cell's trilinear field moves it (what the surface embedded there does); a node outside
  // them (beyond the organ, where the two grids' cells differ) takes the mean displacement of
  // its spring neighbours that moved, spread out a few rings. Velocities likewise: the tissue
  // under a sliding probe is moving, and a lattice handed over at rest would jolt the hand.
  // Allocation-free (the scratch is sized at begin()).
  void takeDeformation(const Grasp& from) noexcept;

  // Two hands on one lattice, servo side, allocation-free: a second hand's jaws join the solve
  // at the surface nearest `tip`, their footprint the first jaws' (as begin() cut it), turned
  // from the surface's normal there onto the one at the new point and carried to it, embedded
  // in the room begin() made for it. False (and nothing joins) unless the grasp holds with
  // jaws, no second hand holds yet, a surface point is within the capture distance and the
  // footprint lies in the lattice.
  bool joinSecondGrip(const Pose& tip) noexcept;
  // The second hand's jaws leave the solve.
  void leaveSecondGrip() noexcept;
  const SecondGrip* secondGrip() const noexcept { return m_second; }
  // Before step() or settle(): where the second hand's tip is this tick.
  void placeSecondGrip(const Pose& tip) noexcept;
  // After step() or settle(): the wrench the tissue exerts on the second hand [mN, mN*mm].
  Wrench secondGripWrench() const noexcept;
  // The force and torque the bonded support takes from the tissue (zero without a support).
  Wrench supportWrench() const noexcept;

  // The jaws' pinch force [mN] from now on (Jaw grip). Until it is set the jaws hold whatever
  // the pull (infinite grip), as before the jaws could slip.
  void setGrip(double grip_mN) noexcept { m_grip_mN = grip_mN; }
  double grip_mN() const noexcept { return m_grip_mN; }
  // Jaw pressure [kPa]: the grip over the jaw's face, pi jawRadius^2; 0 without a jaw bond.
  double jawPressure_kPa() const noexcept;
  // Where the jaws hold the tissue [mm]: the finger's position plus the slip (Coupling: the
  // finger's), at the last step.
  const Eigen::Vector3d& jawCentre() const noexcept { return m_jawCentre; }
  // How far the jaws have slid over the tissue since the grasp began [mm], in the jaw plane.
  const Eigen::Vector3d& slip() const noexcept { return m_slip; }
  // The pull along the jaw plane [mN] the jaws felt at the last step, before any sliding.
  double jawPull_mN() const noexcept { return m_jawPull_mN; }
  // The jaws slid at the last step: the pull along the jaw plane passed 2 mu F_grip.
  bool sliding() const noexcept { return m_sliding; }
  // The slip passed the jaw radius: the tissue has left the jaws (the caller releases).
  bool tissueLeft() const noexcept { return m_slip.norm() > m_settings.jawRadius_mm; }

  GraspState state() const noexcept { return m_state; }
  StepStatus lastStepStatus() const noexcept { return m_lastReport.status; }
  // The last step's status and CG iterations.
  const StepReport& lastStep() const noexcept { return m_lastReport; }
  const Lattice& lattice() const noexcept { return m_lattice; }
  const LatticeSolver& solver() const noexcept { return *m_solver; }
  LatticeSolver& solver() noexcept { return *m_solver; }
  const FingerCoupling& coupling() const noexcept { return m_coupling; }
  const SurfaceBond& gripBond() const noexcept { return m_gripBond; }
  const SurfaceBond& supportBond() const noexcept { return m_supportBond; }
  const GraspSettings& settings() const noexcept { return m_settings; }
  // Copies the node positions and the finger's rotation since grasp start into the first
  // #nodes columns of `out`; it allocates only when `out` has fewer columns than that.
  void snapshot(LatticeSnapshot& out) const noexcept;
  // The finger pose for a tip pose, after begin().
  Pose fingerPose(const Pose& tip) const noexcept;
  const Pose& graspPose() const noexcept { return m_graspPose; }
  double springConstant() const noexcept { return m_lattice.springConstant; }
  // The tissue's strain at the grip [1]: the mean |l - l0| / l0 of the springs within reach of
  // the grasp point (both ends, at rest: twice the jaw radius, or r0), weighted by rest
  // length. A mean over a ball of the instrument's size rather than the largest spring's: at
  // a bonded jaw's edge the finest spring's strain grows without bound as cells shrink.
  double gripStrain() const noexcept;

 private:
  Pose placeFinger(const Pose& tip) noexcept;  // op node target and anchors
  // The jaws' footprint at p0, bonded through the cells it lies in; cellSize_mm sets the edge
  // correction and the patch's sampling.
  // `patch` (if given) gets the footprint's points.
  SurfaceBond jawBond(const Eigen::Vector3d& p0, double cellSize_mm,
                      SurfacePatch* patch = nullptr) const;
  // A bond's stiffness per area in a cell, gamma E / L_cell [mN/mm^3].
  double bondStiffnessPerArea(int cell) const;
  Wrench wrenchAt(const Pose& finger) const noexcept;
  // contactStiffness(): a nudge of the jaws along the surface at `closest`, one step, and the
  // lattice back at rest.
  void measureContactStiffness(const ClosestPoint& closest) noexcept;
  // Jaw grip, after the lattice stepped: slides the jaws (a return-mapping step) until the
  // bond's pull along the jaw plane is at most 2 mu F_grip.
  void holdByFriction() noexcept;

  const MeshBvh* m_bvh;
  GraspSettings m_settings;
  GraspState m_state = GraspState::Idle;
  StepReport m_lastReport;
  Lattice m_lattice;
  std::unique_ptr<LatticeSolver> m_solver;
  FingerCoupling m_coupling;
  SurfaceBond m_gripBond, m_supportBond;
  const SecondGrip* m_second = nullptr;  // &m_secondSlot while a second hand holds, else null
  SecondGrip m_secondSlot;               // its bond has room for the footprint (begin())
  // The first jaws' footprint normal at p0 (the face's there), and the points a second hand's
  // footprint is moved to (joinSecondGrip).
  Eigen::Vector3d m_gripNormal = Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Vector3d> m_secondPoints;
  std::vector<int> m_strainSprings;  // lattice springs that gripStrain() averages
  // takeDeformation()'s scratch: 6 x #nodes displacements [mm] and velocities [mm/s] summed,
  // and per node how many summed (-1: placed already).
  Eigen::Matrix<double, 6, Eigen::Dynamic> m_transfer;
  std::vector<int> m_transferCount;
  // Jaw grip: the footprint's points about the grasp point [mm] and areas [mm^2] as begin()
  // cut them, room for them moved (slideGrip), its bond's gamma E [kPa], and its centre.
  std::vector<Eigen::Vector3d> m_footprintOffsets, m_footprintMoved;
  std::vector<double> m_footprintAreas;
  double m_gripStiffness = 0.0;
  double m_contactStiffness = 0.0;  // [mN/mm], contactStiffness()
  Eigen::Vector3d m_gripPoint = Eigen::Vector3d::Zero();
  Pose m_graspPose;                                                         // (p0, q0)
  Eigen::Quaterniond m_fingerOrientation = Eigen::Quaterniond::Identity();  // at the last step
  Eigen::Vector3d m_tipStart = Eigen::Vector3d::Zero();
  int m_relaxedTicks = 0;   // at rest, in a row
  int m_relaxingTicks = 0;  // since the release
  int m_releaseRamp = 0;    // ticks the jaws take to let go
  int m_releaseTicks = 0;   // of which are still to come
  // Jaws that slip: the pinch force, the jaw plane's normal at grasp start (the jaws' closing
  // direction, the stylus's y),
  // the slide so far, and the jaws' pose at the last step.
  double m_grip_mN = std::numeric_limits<double>::infinity();
  Eigen::Vector3d m_jawNormal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d m_slip = Eigen::Vector3d::Zero();
  Eigen::Vector3d m_jawCentre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d m_jawTurn = Eigen::Matrix3d::Identity();
  double m_jawPull_mN = 0.0;
  bool m_sliding = false;
};

}  // namespace palpa::core
