// palpa bench sections 3 and 4: what the lattice's cell size and the surface interpolant cost
// and what they buy, against a fine reference lattice, the paper's Fig. 12 comparison, and two
// closed-form elasticity cases (plate compression, flat punch) on blocks built directly.
// Section 3's force error against the finite-element reference is femSpeedVsError
// (fem_accuracy.cpp, beside the reference's cases).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "bench_sections.h"
#include "palpa/core/calibration.h"
#include "palpa/core/grasp.h"
#include "palpa/core/lattice.h"
#include "palpa/core/lattice_solver.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/core/surface_model.h"

namespace palpa::app::bench {
namespace {

using core::Interpolant;
using Clock = std::chrono::steady_clock;

double microsecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::micro>(Clock::now() - start).count();
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t half = values.size() / 2;
  return values.size() % 2 ? values[half] : 0.5 * (values[half - 1] + values[half]);
}

const char* interpolantName(Interpolant kind) {
  switch (kind) {
    case Interpolant::Coons:
      return "coons";
    case Interpolant::CoonsPaper:
      return "coons-paper";
    case Interpolant::Trilinear:
      break;
  }
  return "trilinear";
}

// ---------------------------------------------------------------------------------------------
// The sphere scene: the paper's sphere (r = 45 mm, sec. 5) grasped at its top pole, in a
// region 100 mm across whatever the cell size (n = 100 / L cells), so that every lattice holds
// the same piece of the object and only the discretisation differs. The finger's reach is the
// paper's large pinch, r0 = 30 mm, fixed in mm: eq. (2) scales h with the cell volume, so the
// total coupling stiffness does not depend on L either.

constexpr double kSphereRadius_mm = 45.0;
constexpr double kRegion_mm = 100.0;
constexpr double kReach_mm = 30.0;

struct SphereScene {
  SphereScene(const core::TriangleMesh& mesh, const core::MeshBvh& bvh, double cellSize,
              double youngsModulus_kPa)
      : grasp(bvh, settingsFor(cellSize, youngsModulus_kPa)) {
    tip.position = Eigen::Vector3d(0, 0, mesh.bounds().max().z() + 1.0);
    start = grasp.begin(tip);
  }

  static core::GraspSettings settingsFor(double cellSize, double E) {
    core::GraspSettings s;
    s.lattice.cellSize_mm = cellSize;
    s.lattice.cells = static_cast<int>(std::lround(kRegion_mm / cellSize));
    s.youngsModulus_kPa = E;
    s.r0_mm = kReach_mm;
    return s;
  }

  core::Pose pulled(double distance_mm) const {
    core::Pose p = tip;
    p.position.z() += distance_mm;
    return p;
  }

  // The static equilibrium at a pull of `distance` mm along +z, reached in 2 mm increments so
  // that each Newton solve starts close to its answer. Returns the wrench on the hand.
  core::Wrench settleAt(double distance_mm) {
    core::Wrench wrench;
    const int increments = std::max(1, static_cast<int>(std::ceil(distance_mm / 2.0)));
    for (int k = 1; k <= increments; ++k)
      wrench = grasp.settle(pulled(distance_mm * k / increments));
    // The static solve's CG is loose (1e-4 relative) on purpose; a few more passes converge it.
    for (int pass = 0; pass < 5 && grasp.lastStepStatus() != core::StepStatus::Ok; ++pass)
      wrench = grasp.settle(pulled(distance_mm));
    return wrench;
  }

  core::Grasp grasp;
  core::Pose tip;
  core::GraspStart start;
};

// Distances between corresponding vertices of two deformed copies of the same mesh [mm], over
// the vertices that moved in either (the unmoved far side would only dilute the RMS). The
// attach step appends the vertices of its subdivision after the original ones, so the first
// `originalVertices` correspond one to one whatever the cell size.
struct SurfaceDistance {
  double rms = 0.0;
  double max = 0.0;
  int count = 0;
};

SurfaceDistance surfaceDistance(const core::SurfaceModel& a, const core::SurfaceModel& b,
                                int originalVertices) {
  SurfaceDistance result;
  double sum = 0.0;
  for (int v = 0; v < originalVertices; ++v) {
    const bool aMoved = (a.positions().col(v) - a.mesh().vertex(v)).norm() > 1e-9;
    const bool bMoved = (b.positions().col(v) - b.mesh().vertex(v)).norm() > 1e-9;
    if (!aMoved && !bMoved) continue;
    const double d = (a.positions().col(v) - b.positions().col(v)).norm();
    sum += d * d;
    result.max = std::max(result.max, d);
    ++result.count;
  }
  result.rms = result.count > 0 ? std::sqrt(sum / result.count) : 0.0;
  return result;
}

// ---------------------------------------------------------------------------------------------
// Analytic cases on blocks built directly. E = 10 kPa (the paper's experiments), k from the
// lattice calibration, so the lattice's own small-strain [100] modulus 144/19 k/L is E and its
// Poisson's ratio is 5/19 (method.md, "Calibration"; calibration.h).

constexpr double kAnalyticModulus_kPa = 10.0;

// The cells of a box of nx x ny x nz cells with its corner at the origin. RegionGrid is cubic,
// so the grid is as large as the largest side and only the box's cells are laid.
core::Lattice makeBox(int nx, int ny, int nz, double cellSize, double k) {
  core::RegionGrid grid;
  grid.cells = std::max({nx, ny, nz});
  grid.cellSize = cellSize;
  grid.origin.setZero();
  std::vector<Eigen::Vector3i> cells;
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) cells.emplace_back(x, y, z);
    }
  }
  return core::assembleLattice(grid, cells, k, 1.06e-6);
}

core::SolverSettings staticSettings() {
  // Tight CG: these are references, not haptic steps.
  core::SolverSettings settings;
  settings.maxCgIterations = 20000;
  settings.cgTolerance = 1e-10;
  return settings;
}

// Uniaxial stress: a block of base w x w and height h between frictionless plates, its top face
// pushed down by d. Bottom nodes held in z only, top nodes driven in z only, and three pins
// against rigid drift in x and y; everything else free, so the sides bulge freely and the
// stress is uniaxial: F = E A d / h with A = w^2.
nlohmann::json plateCompression(double cellSize, int base, int height) {
  const double k =
      core::springConstantFor(kAnalyticModulus_kPa, cellSize, core::Calibration::Lattice);
  const core::Lattice lattice = makeBox(base, base, height, cellSize, k);
  core::LatticeSolver solver(lattice, staticSettings());
  const double h = height * cellSize;
  const double w = base * cellSize;
  const double strain = 0.002;  // small: the formula is linear elasticity
  const double d = strain * h;
  std::vector<int> top;
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    const Eigen::Vector3i g = lattice.nodeGrid[node];
    if (g.z() == 0) solver.constrainAxis(node, 2, 0.0);
    if (g.z() == height) {
      solver.constrainAxis(node, 2, h - d);
      top.push_back(node);
    }
  }
  solver.constrainAxis(lattice.nodeAt({0, 0, 0}), 0, 0.0);
  solver.constrainAxis(lattice.nodeAt({0, 0, 0}), 1, 0.0);
  solver.constrainAxis(lattice.nodeAt({base, 0, 0}), 1, 0.0);
  solver.solveStatic(50, 1e-9 * k * cellSize);
  double measured = 0.0;
  for (const int node : top) measured += solver.springForceOn(node).z();  // springs push up
  const double area = w * w;
  const double E = core::effectiveModulus(k, cellSize);  // = kAnalyticModulus_kPa
  const double expected = E * area * d / h;
  return {{"case", "plate_compression"},
          {"cell_mm", cellSize},
          {"E_kPa", E},
          {"area_mm2", area},
          {"d_mm", d},
          {"h_mm", h},
          {"expected_mN", expected},
          {"measured_mN", measured},
          {"rel_error", std::abs(measured - expected) / expected},
          {"formula", "F = E A d / h"},
          {"nu", core::latticePoissonRatio()},
          {"note",
           "homogeneous uniaxial stress; k is calibrated on exactly this state (E = 144/19 k/L), "
           "so the residual is only the 0.2% strain's geometric nonlinearity; nu is not in the "
           "formula and is given for reference"}};
}

// A rigid flat circular punch pressed d into a large block (Boussinesq; e.g. Johnson, Contact
// Mechanics, ch. 3): F = 2 a E d / (1 - nu^2), frictionless. Modelled as a quarter of the
// block by symmetry: the planes x = 0 and y = 0 are held in their normal direction, and cells
// on those planes lay their in-plane springs at half the full block's multiplicity, so the
// quarter stores exactly a quarter of the full block's energy and F = 4 F_quarter. The punch
// is the top nodes within radius R of the axis, driven in z only (frictionless); a is the
// radius of the circle of the same area as the punch's nodes, L^2 each. The bottom (depth
// `depth` cells) is fixed; the far sides are free.
nlohmann::json flatPunch(double cellSize, int radiusCells, int width, int depth) {
  const double k =
      core::springConstantFor(kAnalyticModulus_kPa, cellSize, core::Calibration::Lattice);
  const core::Lattice lattice = makeBox(width, width, depth, cellSize, k);
  core::LatticeSolver solver(lattice, staticSettings());
  const double R = radiusCells * cellSize;
  const double d = 0.005 * R;  // small against a: linear elasticity
  const double topZ = depth * cellSize;
  std::vector<int> punch;
  int fullPunchNodes = 0;  // in the whole block: nodes on a symmetry plane count 2, the axis 1
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    const Eigen::Vector3i g = lattice.nodeGrid[node];
    if (g.z() == 0) {
      solver.constrainNode(node, lattice.restPositions.col(node));
      continue;
    }
    if (g.x() == 0) solver.constrainAxis(node, 0, 0.0);
    if (g.y() == 0) solver.constrainAxis(node, 1, 0.0);
    if (g.z() == depth && g.x() * g.x() + g.y() * g.y() <= radiusCells * radiusCells) {
      solver.constrainAxis(node, 2, topZ - d);
      punch.push_back(node);
      fullPunchNodes += (g.x() == 0 ? 1 : 2) * (g.y() == 0 ? 1 : 2);
    }
  }
  solver.solveStatic(50, 1e-9 * k * cellSize);
  double quarter = 0.0;
  for (const int node : punch) quarter += solver.springForceOn(node).z();
  const double measured = 4.0 * quarter;
  const double a = cellSize * std::sqrt(fullPunchNodes / std::numbers::pi);
  const double E = core::effectiveModulus(k, cellSize);
  const double nu = core::latticePoissonRatio();
  const double expected = 2.0 * a * E * d / (1.0 - nu * nu);
  return {{"case", "flat_punch"},
          {"cell_mm", cellSize},
          {"E_kPa", E},
          {"a_mm", a},
          {"a_over_cell", a / cellSize},
          {"d_mm", d},
          {"block_mm", {2.0 * width * cellSize, 2.0 * width * cellSize, depth * cellSize}},
          {"depth_over_a", depth * cellSize / a},
          {"expected_mN", expected},
          {"measured_mN", measured},
          {"rel_error", std::abs(measured - expected) / expected},
          {"formula", "F = 2 a E d / (1 - nu^2)"},
          {"nu", nu},
          {"note",
           "E and nu are the lattice's own (144/19 k/L, 5/19); measured stiffer because the "
           "block is a layer ~12 a deep on a fixed base, not a half-space (deepening it, "
           "a/L = 3: +13% at 6 a, +6% at 12 a, +3.5% at 18 a), partly offset by the punch edge "
           "resolved to whole cells (a/L = 2 is ~3% softer than a/L = 4); the lattice's cubic "
           "anisotropy (Zener ratio 2 C44 / (C11 - C12) = 10/9, near isotropic) is not separated "
           "out"}};
}

}  // namespace

nlohmann::json speedVsError(const BenchOptions& options) {
  const bool quick = options.quick;
  const double pull_mm = 10.0;
  const double E = 10.0;  // [kPa], the paper's experiments
  const std::vector<double> cellSizes =
      quick ? std::vector<double>{25.0, 12.5}
            : std::vector<double>{25.0, kRegion_mm / 6.0, 12.5, kRegion_mm / 12.0, 6.25};
  // The reference: a quarter of the coarsest cell (quick), an eighth (full).
  const double referenceCell = quick ? 6.25 : 3.125;
  const int stepTicks = quick ? 150 : 1000;
  const int surfaceRepetitions = quick ? 7 : 31;
  const Interpolant kinds[] = {Interpolant::Coons, Interpolant::CoonsPaper, Interpolant::Trilinear};

  const core::TriangleMesh mesh = core::makeSphere(kSphereRadius_mm, 48);
  const core::MeshBvh bvh(mesh);
  const int originalVertices = mesh.vertexCount();

  // Reference force and surface (coons, the method's default interpolant).
  SphereScene reference(mesh, bvh, referenceCell, E);
  const core::Wrench referenceWrench = reference.settleAt(pull_mm);
  core::SurfaceModel referenceSurface(mesh);
  core::LatticeSnapshot snapshot;
  referenceSurface.attach(reference.grasp.lattice(), reference.start.build.marked,
                          Interpolant::Coons);
  reference.grasp.snapshot(snapshot);
  referenceSurface.update(snapshot);

  nlohmann::json points = nlohmann::json::array();
  for (const double L : cellSizes) {
    SphereScene scene(mesh, bvh, L, E);
    // Step cost while pulling: the ramp to the pull over stepTicks ticks, as in the servo loop.
    std::vector<double> stepTimes;
    stepTimes.reserve(stepTicks);
    for (int tick = 1; tick <= stepTicks; ++tick) {
      const core::Pose p = scene.pulled(pull_mm * tick / stepTicks);
      const Clock::time_point t0 = Clock::now();
      scene.grasp.step(p);
      stepTimes.push_back(microsecondsSince(t0));
    }
    const double step_us = median(stepTimes);
    const core::Wrench wrench = scene.settleAt(pull_mm);
    const double forceError =
        (wrench.force - referenceWrench.force).norm() / referenceWrench.force.norm();
    scene.grasp.snapshot(snapshot);
    for (const Interpolant kind : kinds) {
      core::SurfaceModel surface(mesh);
      surface.attach(scene.grasp.lattice(), scene.start.build.marked, kind);
      std::vector<double> updateTimes;
      for (int r = 0; r < surfaceRepetitions; ++r) {
        const Clock::time_point t0 = Clock::now();
        surface.update(snapshot);
        updateTimes.push_back(microsecondsSince(t0));
      }
      const SurfaceDistance distance = surfaceDistance(surface, referenceSurface, originalVertices);
      points.push_back({{"cell_mm", L},
                        {"interpolant", interpolantName(kind)},
                        {"step_us", step_us},
                        {"surface_us", median(updateTimes)},
                        {"force_mN", wrench.force.norm()},
                        {"force_error_rel", forceError},
                        {"surface_rms_mm", distance.rms},
                        {"surface_max_mm", distance.max}});
    }
  }

  nlohmann::json analytic = nlohmann::json::array();
  analytic.push_back(plateCompression(10.0, 6, 4));
  // The punch in a block 24 a wide and 12 a deep, at 2 cells across its radius (quick) and at
  // 2, 3 and 4 (full): the block grows with the resolution so that only the punch's
  // discretisation changes. 48^3 cells take ~20 s on a loaded 2-core machine.
  analytic.push_back(flatPunch(5.0, 2, 24, 24));
  if (!quick) {
    analytic.push_back(flatPunch(5.0, 3, 36, 36));
    analytic.push_back(flatPunch(5.0, 4, 48, 48));
  }

  char scene[320];
  std::snprintf(scene, sizeof scene,
                "sphere r=%.0f mm (%d triangles), E=%.0f kPa, grasped at the top pole in a "
                "%.0f mm region, r0=%.0f mm, pulled %.0f mm along +z and settled (static "
                "equilibrium); force_mN = |F| on the hand; surface errors against the "
                "reference's coons surface over the moved vertices",
                kSphereRadius_mm, mesh.triangleCount(), E, kRegion_mm, kReach_mm, pull_mm);
  return {{"points", points},
          {"reference", {{"cell_mm", referenceCell}, {"force_mN", referenceWrench.force.norm()}}},
          {"scene", scene},
          {"analytic", analytic},
          {"fem", femSpeedVsError(options)}};
}

nlohmann::json meshSizeIndependence(const BenchOptions& /*options*/) {
  // The paper's Fig. 12 as in SurfaceModel.ShapeHardlyDependsOnTheCellSize: the sphere (48
  // divisions) pulled 20 mm at its top with 25 mm cells (4^3) and 8.3 mm cells (12^3), both
  // regions 100 mm across, r0 = 30 mm, default (liver) material; a 1 s ramp and a 0.5 s hold
  // stepped at 1 ms. It is cheap enough (~2 x 1500 steps) that quick runs it whole.
  const double pull_mm = 20.0;
  const int rampTicks = 1000;
  const int holdTicks = 500;
  const core::TriangleMesh mesh = core::makeSphere(kSphereRadius_mm, 48);
  const core::MeshBvh bvh(mesh);

  struct Result {
    core::Wrench wrench;
    core::SurfaceModel surface;
  };
  auto run = [&](double cellSize, int cells) {
    core::GraspSettings settings;
    settings.lattice.cellSize_mm = cellSize;
    settings.lattice.cells = cells;
    settings.r0_mm = kReach_mm;
    core::Grasp grasp(bvh, settings);
    core::Pose tip;
    tip.position = Eigen::Vector3d(0, 0, mesh.bounds().max().z() + 1.0);
    const core::GraspStart start = grasp.begin(tip);
    Result result{{}, core::SurfaceModel(mesh)};
    result.surface.attach(grasp.lattice(), start.build.marked, Interpolant::Coons);
    for (int tick = 1; tick <= rampTicks + holdTicks; ++tick) {
      core::Pose p = tip;
      p.position.z() += pull_mm * std::min(tick, rampTicks) / rampTicks;
      result.wrench = grasp.step(p);
    }
    core::LatticeSnapshot snapshot;
    grasp.snapshot(snapshot);
    result.surface.update(snapshot);
    return result;
  };
  const double coarseCell = 25.0;
  const double fineCell = kRegion_mm / 12.0;
  const Result coarse = run(coarseCell, 4);
  const Result fine = run(fineCell, 12);
  const SurfaceDistance distance =
      surfaceDistance(coarse.surface, fine.surface, mesh.vertexCount());
  const double forceCoarse = coarse.wrench.force.norm();
  const double forceFine = fine.wrench.force.norm();
  return {{"coarse_cell_mm", coarseCell},
          {"fine_cell_mm", fineCell},
          {"pull_mm", pull_mm},
          {"force_coarse_mN", forceCoarse},
          {"force_fine_mN", forceFine},
          {"force_rel_diff", std::abs(forceCoarse - forceFine) / forceFine},
          {"shape_rms_mm", distance.rms},
          {"shape_max_mm", distance.max},
          {"r0_mm", kReach_mm}};
}

}  // namespace palpa::app::bench
