// palpa bench, section 5: the hard cases at the haptic time step (1 ms). Every case runs on
// procedural meshes, so the installed binary needs no files. Each one drives a grasp (or the
// whole servo loop), then holds the finger still, and is judged the same way:
//   - no step with a non-finite force, lattice position or surface position;
//   - the force is at most kForceFactor times the "rigid-lattice force": what the grip would
//     feel if no lattice node followed the finger at all (the coupling springs h_i stretched
//     from the nodes' rest positions to their anchors, plus the operation node's springs
//     stretched by its own displacement). Fixing more degrees of freedom only stiffens a
//     linear lattice, so a quasi-static response stays below it; a blow-up does not;
//   - while the finger is held, the total energy (kinetic + springs + coupling) never rises
//     above its value at the start of the hold by more than kEnergyGrowth (relative);
//   - a grasp that cannot be built reports a status (NoContact, BuildFailed) and never throws.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bench_sections.h"
#include "palpa/core/grasp.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/core/surface_model.h"
#include "palpa/haptics/servo_loop.h"

namespace palpa::app::bench {
namespace {

using core::Pose;
using core::Wrench;

constexpr double kDt_s = 1e-3;               // the haptic tick, 1 kHz
constexpr double kForceFactor = 2.0;         // times the rigid-lattice force
constexpr double kEnergyGrowth = 1e-3;       // relative rise allowed over the hold's start
constexpr double kEnergyRounding_uJ = 1e-9;  // absolute allowance for rounding near zero energy
const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, fmt, a, b, c);
  return buffer;
}

const char* graspStatusName(core::GraspStatus status) {
  switch (status) {
    case core::GraspStatus::Started:
      return "Started";
    case core::GraspStatus::NoContact:
      return "NoContact";
    case core::GraspStatus::BuildFailed:
      return "BuildFailed";
  }
  return "?";
}

const char* buildStatusName(core::BuildStatus status) {
  switch (status) {
    case core::BuildStatus::Ok:
      return "Ok";
    case core::BuildStatus::NoSurface:
      return "NoSurface";
    case core::BuildStatus::NoCells:
      return "NoCells";
    case core::BuildStatus::WholeObject:
      return "WholeObject";
  }
  return "?";
}

double energyOf(const core::LatticeSolver& solver) {
  return solver.kineticEnergy() + solver.potentialEnergy();  // [uJ]
}

// Sum of the spring stiffnesses at the operation node [mN/mm]: how hard its springs pull
// back per mm when the node moves and its neighbours do not.
double operationNodeStiffness(const core::Lattice& lattice) {
  double k = 0.0;
  for (const core::Spring& spring : lattice.springs) {
    if (spring.i == lattice.operationNode || spring.j == lattice.operationNode)
      k += spring.stiffness;
  }
  return k;
}

// The force the grip would feel if the lattice stayed at rest [mN], for the finger as the last
// step placed it: an upper bound on a quasi-static response, the scale of a sane one.
double rigidLatticeForce(const core::Grasp& grasp, double operationStiffness) {
  const core::LatticeSolver& solver = grasp.solver();
  const core::Lattice& lattice = grasp.lattice();
  const std::span<const int> nodes = solver.couplingNodes();
  const std::span<const double> stiffness = solver.couplingStiffness();
  const Eigen::Matrix3Xd& anchors = solver.couplingAnchors();
  double force = 0.0;
  for (std::size_t c = 0; c < nodes.size(); ++c) {
    const Eigen::Vector3d stretch =
        anchors.col(static_cast<Eigen::Index>(c)) - lattice.restPositions.col(nodes[c]);
    force += stiffness[c] * stretch.norm();
  }
  const int op = lattice.operationNode;
  const Eigen::Vector3d moved = solver.positions().col(op) - lattice.restPositions.col(op);
  return force + operationStiffness * moved.norm();
}

// What a case saw, over all its steps.
struct Trace {
  int steps = 0;
  int nanCount = 0;
  int notConverged = 0;    // CG hit its cap (the step is still taken)
  int badNormalSteps = 0;  // surface normals non-finite (the render side's problem)
  double maxEnergy = 0.0;  // [uJ]
  double maxForce = 0.0;   // [mN]
  double maxRigidForce = 0.0;
  double holdStartEnergy = 0.0;  // the settled value the hold is compared with [uJ]
  double maxHoldEnergy = 0.0;
  double finalEnergy = 0.0;
  double finalKinetic = 0.0;
  Eigen::Vector3d holdStartForce = Eigen::Vector3d::Zero();
  Eigen::Vector3d finalForce = Eigen::Vector3d::Zero();
  bool held = false;  // the hold phase was reached with a finite state
};

// One object, its BVH, a grasp on it and (optionally) the surface that follows the lattice.
// Not movable: the BVH and the grasp point into the mesh.
struct Scene {
  Scene(core::TriangleMesh triangles, const core::GraspSettings& settings, const Pose& tipPose,
        bool withSurface)
      : mesh(std::move(triangles)), bvh(mesh), grasp(bvh, settings), tip(tipPose) {
    start = grasp.begin(tip);
    if (start.status == core::GraspStatus::Started && withSurface) {
      surface.emplace(mesh);
      const SurfaceAttachInfo info = attachSurface();
      movedVertices = info.moved;
      splitEdges = info.split;
    }
    if (start.status == core::GraspStatus::Started) {
      operationStiffness = operationNodeStiffness(grasp.lattice());
    }
  }
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  struct SurfaceAttachInfo {
    int moved = 0;
    int split = 0;
  };
  SurfaceAttachInfo attachSurface() {
    const core::SurfaceAttach a =
        surface->attach(grasp.lattice(), start.build.marked, core::Interpolant::Coons, true);
    return {a.movedVertices, a.splitEdges};
  }

  Pose moved(const Eigen::Vector3d& d_mm, double angle_rad = 0.0,
             const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ()) const {
    Pose p = tip;
    p.position += d_mm;
    p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(angle_rad, axis)) * tip.orientation;
    return p;
  }

  core::TriangleMesh mesh;
  core::MeshBvh bvh;
  core::Grasp grasp;
  Pose tip;
  core::GraspStart start;
  std::optional<core::SurfaceModel> surface;
  core::LatticeSnapshot snapshot;
  double operationStiffness = 0.0;  // [mN/mm]
  int movedVertices = 0;
  int splitEdges = 0;
};

// Drives the grasp with poseAt(tick) for moveTicks, then holds the last pose: settleTicks to
// let it come to rest (the hold's reference energy is taken at their end), then holdTicks.
template <class PoseAt>
Trace drive(Scene& scene, int moveTicks, int settleTicks, int holdTicks, PoseAt poseAt) {
  Trace trace;
  const int total = moveTicks + settleTicks + holdTicks;
  const int holdStart = moveTicks + settleTicks;  // first tick of the hold
  Pose last = scene.tip;
  for (int tick = 0; tick < total; ++tick) {
    if (tick < moveTicks) last = poseAt(tick);
    const Wrench w = scene.grasp.step(last);
    ++trace.steps;
    const core::StepStatus status = scene.grasp.lastStepStatus();
    if (status == core::StepStatus::NotConverged) ++trace.notConverged;
    const core::LatticeSolver& solver = scene.grasp.solver();
    bool finite = status != core::StepStatus::NonFinite && w.force.allFinite() &&
                  w.torque.allFinite() && solver.positions().allFinite();
    if (scene.surface) {
      scene.grasp.snapshot(scene.snapshot);
      scene.surface->update(scene.snapshot);
      finite = finite && scene.surface->positions().allFinite();
      if (!scene.surface->normals().allFinite()) ++trace.badNormalSteps;
    }
    const double e = energyOf(solver);
    if (!finite || !std::isfinite(e)) {
      ++trace.nanCount;
      continue;
    }
    const double f = w.force.norm();
    trace.maxEnergy = std::max(trace.maxEnergy, e);
    trace.maxForce = std::max(trace.maxForce, f);
    trace.maxRigidForce =
        std::max(trace.maxRigidForce, rigidLatticeForce(scene.grasp, scene.operationStiffness));
    if (tick == holdStart - 1) {
      trace.holdStartEnergy = e;
      trace.holdStartForce = w.force;
      trace.maxHoldEnergy = e;
      trace.held = true;
    }
    if (tick >= holdStart) trace.maxHoldEnergy = std::max(trace.maxHoldEnergy, e);
    trace.finalEnergy = e;
    trace.finalKinetic = solver.kineticEnergy();
    trace.finalForce = w.force;
  }
  return trace;
}

struct CaseResult {
  std::string name;
  bool pass = false;
  Trace trace;
  std::string criterion;
  std::string note;
  double limitFraction = 0.0;  // the largest share of a limit used; > 1 fails
  std::optional<double> simulated_s;
};

const std::string kCommonCriterion =
    "no non-finite force or position; |F| <= 2 x the rigid-lattice force (the grip's pull if "
    "no node followed); held energy <= (1 + 1e-3) x its value at the hold's start";

// The shared judgement of a driven grasp; `extraPass` and `extra` add a case's own check.
CaseResult judge(std::string name, const Scene& scene, const Trace& trace, std::string criterion,
                 bool extraPass = true, const std::string& extra = "") {
  CaseResult result;
  result.name = std::move(name);
  result.trace = trace;
  result.criterion = std::move(criterion);
  const double forceBound = kForceFactor * trace.maxRigidForce;
  const double forceShare =
      forceBound > 0.0 ? trace.maxForce / forceBound : (trace.maxForce > 1e-9 ? 2.0 : 0.0);
  const double allowance = kEnergyGrowth * trace.holdStartEnergy + kEnergyRounding_uJ;
  const double energyShare = std::max(0.0, trace.maxHoldEnergy - trace.holdStartEnergy) / allowance;
  result.limitFraction = std::max(forceShare, energyShare);
  const bool forceOk = std::isfinite(trace.maxForce) && forceShare <= 1.0;
  const bool energyOk = std::isfinite(trace.maxEnergy) && energyShare <= 1.0;
  result.pass = trace.nanCount == 0 && trace.held && forceOk && energyOk && extraPass;
  if (trace.nanCount > 0 || !trace.held) result.limitFraction = std::max(result.limitFraction, 2.0);
  if (!extraPass) result.limitFraction = std::max(result.limitFraction, 2.0);
  result.note = format("force bound %.4g mN (%.0f%% used); energy at hold start %.4g uJ, ",
                       forceBound, 100.0 * forceShare, trace.holdStartEnergy) +
                format("largest rise over it %.3g uJ (%.0f%% of the allowance); ",
                       trace.maxHoldEnergy - trace.holdStartEnergy, 100.0 * energyShare) +
                format("lattice %.0f nodes, %.0f fixed", scene.grasp.lattice().nodeCount(),
                       scene.grasp.lattice().fixedCount()) +
                ", build " + buildStatusName(scene.start.build.status);
  if (trace.notConverged > 0)
    result.note += format("; CG capped on %.0f steps", trace.notConverged);
  if (scene.surface) {
    result.note += format("; surface: %.0f vertices follow, %.0f edges split", scene.movedVertices,
                          scene.splitEdges);
    if (trace.badNormalSteps > 0)
      result.note += format(", non-finite normals on %.0f steps", trace.badNormalSteps);
  }
  if (!extra.empty()) result.note += "; " + extra;
  return result;
}

// A grasp that did not start: a pass when it said why (NoContact or BuildFailed), which is
// all a bad region may do.
CaseResult notStarted(std::string name, const Scene& scene, std::string criterion) {
  CaseResult result;
  result.name = std::move(name);
  result.criterion = std::move(criterion);
  result.pass = scene.start.status == core::GraspStatus::NoContact ||
                scene.start.status == core::GraspStatus::BuildFailed;
  result.note = std::string("the grasp did not start: ") + graspStatusName(scene.start.status) +
                ", build " + buildStatusName(scene.start.build.status) +
                format(", tip %.3g mm from the surface", scene.start.distance_mm);
  result.limitFraction = 0.0;
  return result;
}

core::GraspSettings liver(double youngsModulus_kPa = 5.0) {
  core::GraspSettings s;  // 4^3 cells of 10 mm, r0 = 15 mm, as tests/core/grasp_scenes.h
  s.youngsModulus_kPa = youngsModulus_kPa;
  s.lattice.cells = 4;
  s.lattice.cellSize_mm = 10.0;
  s.r0_mm = 15.0;
  return s;
}

Pose at(const Eigen::Vector3d& position_mm) {
  Pose p;
  p.position = position_mm;
  return p;
}

// Drives a started grasp and judges it; a grasp that did not start is judged by its status.
template <class PoseAt>
CaseResult runGrasp(const std::string& name, Scene& scene, int moveTicks, int settleTicks,
                    int holdTicks, PoseAt poseAt, const std::string& criterion) {
  if (scene.start.status != core::GraspStatus::Started) return notStarted(name, scene, criterion);
  const Trace trace = drive(scene, moveTicks, settleTicks, holdTicks, poseAt);
  return judge(name, scene, trace, criterion);
}

// ---- The cases ----------------------------------------------------------------------------

int holdTicks(const BenchOptions& options) {
  return options.quick ? 1500 : 5000;
}

CaseResult stiff1MPa(const BenchOptions& options) {
  // 1 MPa at 1 ms: 3x past the explicit limit dt < 0.9 L / sqrt(E / rho) = 0.3 ms (method.md).
  Scene scene(core::makeCube(100.0, 10), liver(1000.0), at({0, 0, 51}), false);
  return runGrasp(
      "stiff_1MPa", scene, 200, 0, holdTicks(options),
      [&](int tick) {
        return scene.moved({0, 0, 2.0 * (tick + 1) / 200.0});
      },
      "E = 1000 kPa, 2 mm pull over 0.2 s on the cube's top; " + kCommonCriterion);
}

CaseResult fingerJump(const BenchOptions& options) {
  // 20 mm in one tick is two 10 mm cells: it would break an explicit scheme.
  Scene scene(core::makeCube(100.0, 10), liver(), at({0, 0, 51}), true);
  return runGrasp(
      "finger_jump", scene, 1, 0, holdTicks(options) + 500,
      [&](int) {
        return scene.moved({0, 0, 20.0});
      },
      "the finger jumps 20 mm (2 cells) outward in one tick; " + kCommonCriterion);
}

CaseResult twist180(const BenchOptions& options) {
  // About a side axis, with a 3 mm pull: the grip turns the top cells over, the hardest twist.
  Scene scene(core::makeCube(100.0, 10), liver(), at({0, 0, 51}), true);
  return runGrasp(
      "twist_180", scene, 300, 0, holdTicks(options),
      [&](int tick) {
        return scene.moved({0, 0, 3.0 * (tick + 1) / 300.0}, M_PI * (tick + 1) / 300.0,
                           Eigen::Vector3d::UnitX());
      },
      "180 degrees about a side axis (x) with a 3 mm pull over 0.3 s; " + kCommonCriterion);
}

core::TriangleMesh scaled(const core::TriangleMesh& mesh, const Eigen::Vector3d& factors) {
  Eigen::Matrix3Xd p = mesh.positions();
  for (int a = 0; a < 3; ++a) p.row(a) *= factors[a];
  return core::TriangleMesh(p, mesh.triangles());
}

CaseResult thinPlate(const BenchOptions& options) {
  // 100 x 100 x 3 mm: the whole plate is thinner than one 10 mm cell. Grasped mid-face, the
  // walk cannot reach the underside (the plate's rim is outside the 40 mm region) and the top
  // face lies on a grid plane, so the walk's region holds no cell: the build must say so.
  // The plate is then grasped with --selection distance, which marks the underside too.
  const std::string criterion =
      "a 100 x 100 x 3 mm plate (thinner than a 10 mm cell), 5 mm pull; the default walk "
      "either builds or reports BuildFailed; if it fails, the distance selection is run; " +
      kCommonCriterion;
  const core::TriangleMesh plate = scaled(core::makeCube(100.0, 10), {1.0, 1.0, 0.03});
  Scene walk(plate, liver(), at({0, 0, 2.5}), true);
  if (walk.start.status == core::GraspStatus::Started) {
    return runGrasp(
        "thin_plate", walk, 300, 0, holdTicks(options),
        [&](int tick) {
          return walk.moved({0, 0, 5.0 * (tick + 1) / 300.0});
        },
        criterion);
  }
  const bool clear = walk.start.status == core::GraspStatus::BuildFailed ||
                     walk.start.status == core::GraspStatus::NoContact;
  const std::string walkNote = std::string("walk selection: ") +
                               graspStatusName(walk.start.status) + ", build " +
                               buildStatusName(walk.start.build.status) + "; then distance: ";
  core::GraspSettings settings = liver();
  settings.lattice.selection = core::SelectionMode::Distance;
  Scene distance(plate, settings, at({0, 0, 2.5}), true);
  CaseResult result = distance.start.status == core::GraspStatus::Started
                          ? runGrasp(
                                "thin_plate", distance, 300, 0, holdTicks(options),
                                [&](int tick) {
                                  return distance.moved({0, 0, 5.0 * (tick + 1) / 300.0});
                                },
                                criterion)
                          : notStarted("thin_plate", distance, criterion);
  result.pass = result.pass && clear;
  result.note = walkNote + result.note;
  return result;
}

CaseResult hugeTriangles(const BenchOptions& options) {
  // makeCube(100, 1): 12 triangles with 100 mm legs against 10 mm cells, so the surface
  // must be subdivided (to edges <= L/2) to follow the lattice at all.
  Scene scene(core::makeCube(100.0, 1), liver(), at({3, -2, 51}), true);
  return runGrasp(
      "huge_triangles", scene, 300, 0, holdTicks(options),
      [&](int tick) {
        return scene.moved({0, 0, 5.0 * (tick + 1) / 300.0});
      },
      "the cube as 12 triangles of 100 mm legs (10x the cell), 5 mm pull; " + kCommonCriterion);
}

// The sphere with the triangles whose centroid satisfies `cut` removed.
template <class Cut>
core::TriangleMesh withoutTriangles(const core::TriangleMesh& mesh, Cut cut) {
  std::vector<int> keep;
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const Eigen::Vector3d c = (mesh.corner(t, 0) + mesh.corner(t, 1) + mesh.corner(t, 2)) / 3.0;
    if (!cut(c)) keep.push_back(t);
  }
  Eigen::Matrix3Xi triangles(3, static_cast<Eigen::Index>(keep.size()));
  for (std::size_t k = 0; k < keep.size(); ++k)
    triangles.col(static_cast<Eigen::Index>(k)) = mesh.triangles().col(keep[k]);
  return core::TriangleMesh(mesh.positions(), triangles);
}

CaseResult openMesh(const BenchOptions& options) {
  // A hole whose rim crosses the grasp region: inside/outside is undefined near it, so the
  // winding number decides which cells are tissue.
  core::TriangleMesh open =
      withoutTriangles(core::makeSphere(45.0, 24),
                       [](const Eigen::Vector3d& c) { return c.x() > 12.0 && c.z() > 0.0; });
  Scene scene(std::move(open), liver(), at({0, 0, 46}), true);
  CaseResult result = runGrasp(
      "open_mesh", scene, 300, 0, holdTicks(options),
      [&](int tick) {
        return scene.moved({0, 0, 5.0 * (tick + 1) / 300.0});
      },
      "the sphere with a hole (x > 12 mm, upper half) reaching into the region, 5 mm pull; " +
          kCommonCriterion);
  result.note += format("; mesh closed: %.0f", scene.mesh.isClosed() ? 1.0 : 0.0);
  return result;
}

CaseResult latticeEdge(const BenchOptions& options) {
  // The cube's corner: the region sticks out of the object on three sides and the operation
  // node is the corner of the tissue, so most of its neighbours are missing.
  Scene scene(core::makeCube(100.0, 10), liver(), at({51, 51, 51}), true);
  const Eigen::Vector3d out = Eigen::Vector3d(1, 1, 1).normalized();
  return runGrasp(
      "grasp_at_lattice_edge", scene, 300, 0, holdTicks(options),
      [&](int tick) { return scene.moved(5.0 * (tick + 1) / 300.0 * out); },
      "grasp at the cube's corner (the region runs off three faces), 5 mm diagonal pull; " +
          kCommonCriterion);
}

CaseResult degenerateTriangles(const BenchOptions& options) {
  // The cube with, around the grasp point (0, 0, 50): a seam of duplicated vertices (same
  // position, new index) under the triangles there, a zero-area triangle with a repeated index,
  // a zero-area triangle of three distinct collinear vertices, and one of a vertex and its
  // duplicate. The closest point may land on any of them.
  const core::TriangleMesh cube = core::makeCube(100.0, 10);
  Eigen::Matrix3Xd p = cube.positions();
  Eigen::Matrix3Xi t = cube.triangles();
  int centre = 0;
  for (int v = 1; v < cube.vertexCount(); ++v) {
    if ((p.col(v) - Eigen::Vector3d(0, 0, 50)).norm() <
        (p.col(centre) - Eigen::Vector3d(0, 0, 50)).norm())
      centre = v;
  }
  const int n = static_cast<int>(p.cols());
  p.conservativeResize(3, n + 4);
  p.col(n) = p.col(centre);                        // the duplicate of the centre vertex
  p.col(n + 1) = Eigen::Vector3d(2.0, 0.0, 50.0);  // collinear with the centre and n + 2
  p.col(n + 2) = Eigen::Vector3d(4.0, 0.0, 50.0);
  p.col(n + 3) = Eigen::Vector3d(0.0, 0.0, 50.0);  // exactly the grasp point
  // Half the triangles around the centre take the duplicate: an open seam through the point.
  int swapped = 0;
  for (int k = 0; k < t.cols(); ++k) {
    for (int c = 0; c < 3; ++c) {
      if (t(c, k) == centre && (swapped++ % 2) == 0) t(c, k) = n;
    }
  }
  const int extra = 4;
  const int m = static_cast<int>(t.cols());
  t.conservativeResize(3, m + extra);
  t.col(m) = Eigen::Vector3i(centre, centre, n + 1);    // repeated index
  t.col(m + 1) = Eigen::Vector3i(n + 3, n + 1, n + 2);  // three collinear vertices
  t.col(m + 2) = Eigen::Vector3i(centre, n, n + 3);     // a vertex, its duplicate, the same point
  t.col(m + 3) = Eigen::Vector3i(n + 3, n + 3, n + 3);  // a point
  Scene scene(core::TriangleMesh(p, t), liver(), at({0, 0, 51}), true);
  CaseResult result = runGrasp(
      "degenerate_triangles", scene, 300, 0, holdTicks(options),
      [&](int tick) {
        return scene.moved({0, 0, 5.0 * (tick + 1) / 300.0});
      },
      "zero-area, repeated-index and duplicated-vertex triangles at the grasp point, 5 mm "
      "pull; " +
          kCommonCriterion);
  return result;
}

// A device the bench sets before each tick; it keeps what it was sent.
class BenchDevice final : public haptics::Device {
 public:
  const haptics::DeviceInfo& info() const noexcept override { return m_info; }
  bool read(haptics::DeviceState& out) noexcept override {
    out = state;
    state.time_s += kDt_s;
    return true;
  }
  void setWrench(const Wrench& wrench) noexcept override { sent = wrench; }

  haptics::DeviceState state;
  Wrench sent;

 private:
  haptics::DeviceInfo m_info = haptics::touchDevice();
};

CaseResult nanPose(const BenchOptions& /*options*/) {
  // Through the whole servo loop (tools, grasp, safety) on a Touch: grasp the sphere's top,
  // pull 4 mm and settle; then 60 ticks of bad poses with the button held (NaN position,
  // NaN orientation, infinite position); then the good pose again, held; then a release and a
  // grasp attempted with a NaN pose, then a good grasp. The rendered force must stay finite,
  // be zero on every bad tick, and the grip must come back as it was.
  CaseResult result;
  result.name = "nan_pose";
  result.criterion =
      "rendered and simulated forces and the lattice always finite; rendered force zero on "
      "every bad tick and <= the Touch's 3.3 N peak; after the bad poses the grasp holds on "
      "(force within 2% of before) with energy <= (1 + 1e-3) x its settled value; a grasp "
      "asked for with a NaN pose does nothing, and the next good one starts";
  const core::TriangleMesh sphere = core::makeSphere(45.0, 24);
  const core::MeshBvh bvh(sphere);
  haptics::ToolSettings tools;
  tools.buildBeside = false;  // inline builds: reproducible
  tools.grasp = liver();
  haptics::ServoSettings servo;
  servo.realtimePriority = false;
  servo.ringCapacity = 256;
  servo.deviceOrigin_mm = Eigen::Vector3d(0, 0, 40);  // the Touch's workspace around the top
  BenchDevice device;
  haptics::ServoLoop loop(device, bvh, tools, servo);
  const double peak_mN = device.info().maxForce_mN;

  Trace& trace = result.trace;
  int badInputs = 0;
  int badOutputs = 0;  // rendered force non-zero on a bad tick
  int overPeak = 0;
  double maxSim = 0.0;
  auto tick = [&](const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation,
                  bool button) -> core::ServoSample {
    device.state.pose.position = position;
    device.state.pose.orientation = orientation;
    device.state.buttons = button ? 1u : 0u;
    const bool bad = !position.allFinite() || !orientation.coeffs().allFinite();
    loop.tick();
    ++trace.steps;
    core::ServoSample sample;
    while (loop.samples().pop(&sample, 1) == 1) {
    }
    const Eigen::Vector3d rendered(sample.force_mN[0], sample.force_mN[1], sample.force_mN[2]);
    const Eigen::Vector3d simulated(sample.simForce_mN[0], sample.simForce_mN[1],
                                    sample.simForce_mN[2]);
    const core::Grasp* grasp = loop.tools().grasp();
    bool finite = rendered.allFinite() && simulated.allFinite() && device.sent.force.allFinite() &&
                  device.sent.torque.allFinite();
    double e = 0.0;
    if (grasp != nullptr) {
      finite = finite && grasp->solver().positions().allFinite();
      e = energyOf(grasp->solver());
      finite = finite && std::isfinite(e);
    }
    if (bad) ++badInputs;
    if (!finite) {
      ++trace.nanCount;
      return sample;
    }
    if (bad && device.sent.force.norm() != 0.0) ++badOutputs;
    if (rendered.norm() > peak_mN * (1.0 + 1e-12)) ++overPeak;
    trace.maxForce = std::max(trace.maxForce, rendered.norm());
    maxSim = std::max(maxSim, simulated.norm());
    trace.maxEnergy = std::max(trace.maxEnergy, e);
    return sample;
  };

  const Eigen::Quaterniond identity = Eigen::Quaterniond::Identity();
  const Eigen::Vector3d grip(0, 0, 46);
  const Eigen::Vector3d pulled(0, 0, 50);
  for (int k = 0; k < 20; ++k) tick(grip, identity, true);
  for (int k = 1; k <= 200; ++k) tick(grip + (pulled - grip) * (k / 200.0), identity, true);
  core::ServoSample before;
  for (int k = 0; k < 800; ++k) before = tick(pulled, identity, true);
  const bool grasping = loop.tools().state() == core::ToolState::Grasping;
  const double settledEnergy = grasping ? energyOf(loop.tools().grasp()->solver()) : 0.0;
  const Eigen::Vector3d forceBefore(before.simForce_mN[0], before.simForce_mN[1],
                                    before.simForce_mN[2]);

  Eigen::Vector3d nanPosition = pulled;
  nanPosition.y() = kNaN;
  const Eigen::Quaterniond nanOrientation(kNaN, 0.0, 0.0, 0.0);
  const Eigen::Vector3d infPosition(std::numeric_limits<double>::infinity(), 0.0, 50.0);
  for (int k = 0; k < 20; ++k) tick(nanPosition, identity, true);
  for (int k = 0; k < 20; ++k) tick(pulled, nanOrientation, true);
  for (int k = 0; k < 20; ++k) tick(infPosition, identity, true);
  double maxHold = 0.0;
  core::ServoSample after;
  for (int k = 0; k < 500; ++k) {
    after = tick(pulled, identity, true);
    if (loop.tools().grasp() != nullptr)
      maxHold = std::max(maxHold, energyOf(loop.tools().grasp()->solver()));
  }
  const bool stillGrasping = loop.tools().state() == core::ToolState::Grasping;
  const Eigen::Vector3d forceAfter(after.simForce_mN[0], after.simForce_mN[1],
                                   after.simForce_mN[2]);
  const double renderedAfter =
      Eigen::Vector3d(after.force_mN[0], after.force_mN[1], after.force_mN[2]).norm();
  const bool recovered = stillGrasping && forceBefore.norm() > 10.0 &&
                         (forceAfter - forceBefore).norm() <= 0.02 * forceBefore.norm() &&
                         renderedAfter > 0.5 * std::min(forceBefore.norm(), peak_mN);

  // Let go, relax, then ask for a grasp with a NaN tip: nothing may start from it.
  for (int k = 0; k < 300; ++k) tick(Eigen::Vector3d(0, 0, 60), identity, false);
  bool startedFromNaN = false;
  for (int k = 0; k < 20; ++k) {
    const core::ServoSample s = tick(nanPosition, identity, true);
    startedFromNaN = startedFromNaN || (s.toolEvents & core::kGraspStarted) != 0;
  }
  for (int k = 0; k < 5; ++k) tick(Eigen::Vector3d(0, 0, 60), identity, false);
  bool regrasped = false;
  for (int k = 0; k < 20; ++k) tick(grip, identity, true);
  for (int k = 1; k <= 100; ++k) {
    const core::ServoSample s = tick(grip + (pulled - grip) * (k / 100.0), identity, true);
    regrasped = s.tool == core::ToolState::Grasping &&
                Eigen::Vector3d(s.force_mN[0], s.force_mN[1], s.force_mN[2]).norm() > 10.0;
  }
  // The direct path too: Grasp::begin with a NaN tip reports NoContact.
  core::Grasp direct(bvh, liver());
  const core::GraspStart nanStart = direct.begin(Pose{nanPosition, identity});
  const bool directOk = nanStart.status == core::GraspStatus::NoContact;

  const double allowance = kEnergyGrowth * settledEnergy + kEnergyRounding_uJ;
  const double energyShare = std::max(0.0, maxHold - settledEnergy) / allowance;
  const double forceShare = trace.maxForce / peak_mN;
  trace.held = grasping;
  trace.holdStartEnergy = settledEnergy;
  trace.maxHoldEnergy = maxHold;
  result.limitFraction = std::max(forceShare, energyShare);
  result.pass = trace.nanCount == 0 && badOutputs == 0 && overPeak == 0 && grasping && recovered &&
                energyShare <= 1.0 && !startedFromNaN && regrasped && directOk;
  if (!result.pass) result.limitFraction = std::max(result.limitFraction, 2.0);
  result.note = format(
                    "%.0f bad input ticks fed (nan_count counts non-finite outputs only); %.0f bad "
                    "ticks rendered non-zero; ",
                    badInputs, badOutputs) +
                format("simulated force before %.4g mN, after %.4g mN, max simulated %.4g mN; ",
                       forceBefore.norm(), forceAfter.norm(), maxSim) +
                format("held energy rose %.3g uJ over %.4g uJ (%.0f%% of the allowance); ",
                       maxHold - settledEnergy, settledEnergy, 100.0 * energyShare) +
                "grasp from a NaN tip: " + (startedFromNaN ? "started (wrong)" : "refused") +
                ", next good grasp " + (regrasped ? "started" : "did not start") +
                ", Grasp::begin(NaN): " + graspStatusName(nanStart.status);
  return result;
}

CaseResult hold10min(const BenchOptions& options) {
  // Pull 8 mm on liver, let it settle 1 s, then hold 60 s (quick) or 600 s: 600,000 steps.
  // At rest the implicit step's fixed point is the static equilibrium, so energy may only
  // decay; a slow drift would show here and not in the short cases.
  const int holdSteps = options.quick ? 60000 : 600000;
  Scene scene(core::makeCube(100.0, 10), liver(), at({0, 0, 51}), false);
  const std::string criterion =
      "8 mm pull, 1 s settle, then the hold; " + kCommonCriterion +
      "; the force drifts < 1% over the hold and the lattice ends at rest (kinetic < 1e-9 of "
      "the energy)";
  if (scene.start.status != core::GraspStatus::Started)
    return notStarted("hold_10min", scene, criterion);
  const Trace trace = drive(scene, 500, 1000, holdSteps, [&](int tick) {
    return scene.moved({0, 0, 8.0 * (tick + 1) / 500.0});
  });
  const double drift = (trace.finalForce - trace.holdStartForce).norm();
  const bool still = trace.finalKinetic <= 1e-9 * trace.maxEnergy + 1e-15;
  const bool driftOk = drift <= 0.01 * trace.holdStartForce.norm();
  CaseResult result = judge("hold_10min", scene, trace, criterion, still && driftOk,
                            format("force drift over the hold %.3g mN of %.4g mN; final kinetic "
                                   "energy %.3g uJ",
                                   drift, trace.holdStartForce.norm(), trace.finalKinetic));
  result.simulated_s = holdSteps * kDt_s;
  return result;
}

template <class Run>
CaseResult guarded(const char* name, Run run, const BenchOptions& options) {
  // A throw is a crash as far as the servo thread is concerned: the case fails, the rest run.
  try {
    return run(options);
  } catch (const std::exception& error) {
    CaseResult result;
    result.name = name;
    result.criterion = "must not throw";
    result.note = std::string("threw: ") + error.what();
    result.limitFraction = 2.0;
    return result;
  }
}

nlohmann::json toJson(const CaseResult& result) {
  nlohmann::json j;
  j["name"] = result.name;
  j["pass"] = result.pass;
  j["max_energy_uJ"] = result.trace.maxEnergy;
  j["max_force_mN"] = result.trace.maxForce;
  j["nan_count"] = result.trace.nanCount;
  j["steps"] = result.trace.steps;
  j["criterion"] = result.criterion;
  if (!result.note.empty()) j["note"] = result.note;
  if (result.simulated_s) j["simulated_s"] = *result.simulated_s;
  return j;
}

}  // namespace

nlohmann::json stability(const BenchOptions& options) {
  std::vector<CaseResult> results;
  results.push_back(guarded("stiff_1MPa", stiff1MPa, options));
  results.push_back(guarded("finger_jump", fingerJump, options));
  results.push_back(guarded("twist_180", twist180, options));
  results.push_back(guarded("thin_plate", thinPlate, options));
  results.push_back(guarded("huge_triangles", hugeTriangles, options));
  results.push_back(guarded("open_mesh", openMesh, options));
  results.push_back(guarded("grasp_at_lattice_edge", latticeEdge, options));
  results.push_back(guarded("degenerate_triangles", degenerateTriangles, options));
  results.push_back(guarded("nan_pose", nanPose, options));
  results.push_back(guarded("hold_10min", hold10min, options));

  nlohmann::json cases = nlohmann::json::array();
  int passed = 0;
  const CaseResult* worst = nullptr;
  for (const CaseResult& result : results) {
    cases.push_back(toJson(result));
    if (result.pass) ++passed;
    // The worst: a failing case before any passing one, else the largest share of a limit.
    const auto rank = [](const CaseResult& r) { return std::pair(!r.pass, r.limitFraction); };
    if (worst == nullptr || rank(result) > rank(*worst)) worst = &result;
  }
  nlohmann::json out;
  out["cases"] = cases;
  out["passed"] = passed;
  out["total"] = static_cast<int>(results.size());
  out["worst"] = worst != nullptr ? worst->name : "";
  return out;
}

}  // namespace palpa::app::bench
