// palpa bench, sections 1, 2 and 7: the paper's Tables 1 and 2 remeasured, the conventional
// model against the method, and the local lattice against the whole organ (time, and the force
// of the same pull). Wall times by std::chrono::steady_clock, single-threaded, medians over
// repetitions; each repetition runs a batch of calls long enough for the clock (a 2^3 step
// takes a few microseconds).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_sections.h"
#include "palpa/core/calibration.h"
#include "palpa/core/finger_coupling.h"
#include "palpa/core/grasp.h"
#include "palpa/core/lattice.h"
#include "palpa/core/lattice_snapshot.h"
#include "palpa/core/lattice_solver.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/core/surface_model.h"
#include "palpa/organs/organ_catalog.h"

namespace palpa::app::bench {
namespace {

using namespace palpa::core;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::json;

// The paper's figures, Tanaka, Hirota, Kaneko 1998, Tables 1 and 2 (Pentium Pro 200), as
// restated in ../shared/method/method.md: spring-model cycle, interpolation of the surface
// only, method total (the 4^3 model + that interpolation) [ms], and lattice build [ms].
struct PaperRow {
  int n;
  double step_ms, surface_ms, total_ms, build_ms;
};
constexpr std::array<PaperRow, 4> kPaper{{{2, 0.5, 1.3, 5.3, 132.0},
                                          {4, 4.0, 4.9, 8.9, 325.0},
                                          {8, 32.0, 19.3, 23.3, 834.0},
                                          {16, 256.0, 76.9, 80.9, 2227.0}}};

const PaperRow* paperRow(int n) {
  for (const PaperRow& row : kPaper) {
    if (row.n == n) return &row;
  }
  return nullptr;
}

// The paper's cube object (sec. 5, Fig. 11): 100 mm edge, centred on the origin, E = 10 kPa
// (the paper's experiments), the "large pinch" r0 = 30 mm and alpha = 1 kg/(s^2 mm^3) of
// eq. (2), pulled 10 mm straight up at the centre of its top face.
constexpr double kCubeEdge_mm = 100.0;
constexpr double kCubeModulus_kPa = 10.0;
constexpr double kCubeR0_mm = 30.0;
constexpr double kAlpha = 1.0;
constexpr double kDensity_kgpmm3 = 1.06e-6;  // tissue, references.md
constexpr double kPull_mm = 10.0;
// The method's model: the paper's 4 x 4 x 4 cells.
constexpr int kMethodCells = 4;

struct Timing {
  int repetitions;
  double repetition_us;  // the length a repetition's batch is sized for
};

Timing timingFor(const BenchOptions& options) {
  // Short batches and many of them: on a loaded machine a batch that the scheduler preempts
  // is an outlier, and the median skips it. Quick: all three sections in about a second.
  return options.quick ? Timing{7, 1000.0} : Timing{31, 2000.0};
}

double median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + static_cast<long>(mid)));
}

double elapsedUs(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

// Median wall time of one call of `work` [us]. A warm-up of about a repetition's length
// (at least one call) sizes the batch; each repetition then times one batch.
template <class Work>
double medianCallUs(Work&& work, const Timing& timing) {
  long calls = 0;
  const Clock::time_point warm = Clock::now();
  double spent_us = 0.0;
  do {
    work();
    ++calls;
    spent_us = elapsedUs(warm);
  } while (spent_us < 0.5 * timing.repetition_us);
  const double perCall_us = spent_us / static_cast<double>(calls);
  const long batch = std::max(1L, std::lround(timing.repetition_us / std::max(perCall_us, 1e-3)));
  std::vector<double> samples;
  for (int rep = 0; rep < timing.repetitions; ++rep) {
    const Clock::time_point t0 = Clock::now();
    for (long k = 0; k < batch; ++k) work();
    samples.push_back(elapsedUs(t0) / static_cast<double>(batch));
  }
  return median(samples);
}

// The finger's motion while a step is timed: core_bench's slow circle and lift around the
// grasp point [mm], the same 2 s over and over, so that every step has work to do.
Eigen::Vector3d fingerOffset(long tick) {
  const double t = 1e-3 * static_cast<double>(tick % 2000);
  return {2.0 * std::sin(3.0 * t), 2.0 * std::cos(3.0 * t) - 2.0, 3.0 * std::sin(t)};
}

// The cube as a full block of n^3 cells of edge 100/n mm, its bottom face (z = -50 mm) fixed
// as if it lay on a table, the operation node at the centre of its top face, coupled to the
// finger by eq. (2). Backward Euler, the default solver.
struct CubeModel {
  Lattice lattice;
  std::unique_ptr<LatticeSolver> solver;
  FingerCoupling coupling;
  Pose grasp;
};

CubeModel makeCubeModel(int n) {
  RegionGrid grid;
  grid.cells = n;
  grid.cellSize = kCubeEdge_mm / n;
  grid.origin = Eigen::Vector3d::Constant(-0.5 * kCubeEdge_mm);
  grid.operationNode = Eigen::Vector3i(n / 2, n / 2, n);
  std::vector<Eigen::Vector3i> cells;
  for (int id = 0; id < grid.cellCount(); ++id) cells.push_back(grid.cellAt(id));
  CubeModel model;
  model.lattice = assembleLattice(
      grid, cells, springConstantFor(kCubeModulus_kPa, grid.cellSize, Calibration::Lattice),
      kDensity_kgpmm3);
  for (int node = 0; node < model.lattice.nodeCount(); ++node) {
    model.lattice.fixed[node] = model.lattice.nodeGrid[node].z() == 0;
  }
  model.lattice.operationNode = model.lattice.nodeAt(grid.operationNode);
  model.solver = std::make_unique<LatticeSolver>(model.lattice, SolverSettings{});
  model.grasp.position = model.lattice.restPositions.col(model.lattice.operationNode);
  model.solver->constrainNode(model.lattice.operationNode, model.grasp.position);
  model.coupling = FingerCoupling(model.lattice, model.grasp, kCubeR0_mm, kAlpha);
  model.solver->setCoupling(model.coupling.nodes(), model.coupling.stiffness());
  return model;
}

// Median haptic tick on the cube [us]: finger placed, anchors moved, one step.
double cubeStepUs(CubeModel& model, const Timing& timing) {
  long tick = 0;
  LatticeSolver& solver = *model.solver;
  return medianCallUs(
      [&] {
        Pose finger = model.grasp;
        finger.position += fingerOffset(tick++);
        solver.constrainNode(model.lattice.operationNode, finger.position);
        model.coupling.anchors(finger, solver.couplingAnchors());
        solver.step();
      },
      timing);
}

// The pull of the comparison: the finger 10 mm straight up, the lattice at its static
// equilibrium there. Returns the force on the hand [mN] (it points against the pull).
Eigen::Vector3d settlePull(CubeModel& model) {
  Pose finger = model.grasp;
  finger.position.z() += kPull_mm;
  LatticeSolver& solver = *model.solver;
  solver.constrainNode(model.lattice.operationNode, finger.position);
  model.coupling.anchors(finger, solver.couplingAnchors());
  solver.solveStatic(500, 1e-7);
  return model.coupling
      .wrench(finger, solver.couplingAnchors(), solver.positions(),
              solver.springForceOn(model.lattice.operationNode))
      .force;
}

LatticeSnapshot snapshotOf(const LatticeSolver& solver, const Eigen::Quaterniond& rotation) {
  LatticeSnapshot snapshot;
  snapshot.positions = solver.positions();
  snapshot.nodes = solver.nodeCount();
  snapshot.fingerRotation = rotation;
  return snapshot;
}

std::vector<int> allTriangles(const TriangleMesh& mesh) {
  std::vector<int> all(mesh.triangleCount());
  std::iota(all.begin(), all.end(), 0);
  return all;
}

// The surface of an n^3 cube model, 12 n^2 triangles with their 6 n^2 + 2 vertices on the
// model's surface nodes (the paper's vertex counts: 26, 98, 386, 1538), carried by the
// method's lattice through the Coons patches. Not subdivided, so the counts stay the paper's.
struct CubeSurface {
  explicit CubeSurface(int n) : surface(makeCube(kCubeEdge_mm, n)) {}
  SurfaceModel surface;
  int vertices = 0;
};

void attachCubeSurface(CubeSurface& cube, const Lattice& lattice) {
  cube.vertices =
      cube.surface.attach(lattice, allTriangles(cube.surface.mesh()), Interpolant::Coons, false)
          .movedVertices;
}

double surfaceUpdateUs(SurfaceModel& surface, const LatticeSnapshot& snapshot,
                       const Timing& timing) {
  return medianCallUs([&] { surface.update(snapshot, nullptr); }, timing);
}

Json ratioOrNull(const PaperRow* paper, double PaperRow::*field, double ours_us) {
  if (paper == nullptr) return nullptr;
  return 1000.0 * (paper->*field) / ours_us;
}

Json paperOrNull(const PaperRow* paper, double PaperRow::*field) {
  if (paper == nullptr) return nullptr;
  return paper->*field;
}

}  // namespace

nlohmann::json paperTables(const BenchOptions& options) {
  const Timing timing = timingFor(options);
  const std::vector<int> sizes =
      options.quick ? std::vector<int>{2, 4, 8} : std::vector<int>{2, 4, 8, 16, 32};

  // Table 2's object: the 45 mm sphere at 99,372 triangles (12 * 91^2) and an 80 mm region
  // whatever n, as core_bench's BM_GraspStart: one object, finer and finer cells.
  const TriangleMesh sphere = makeSphere(45.0, 91);
  const MeshBvh bvh(sphere);
  Pose tip;
  tip.position = Eigen::Vector3d(10.0, 20.0, 45.0).normalized() * 46.0;
  const double buildRegion_mm = 80.0;

  // The method's 4^3 model of the cube: its step is the spring part of the method total, and
  // its pulled shape carries every row's surface.
  CubeModel method = makeCubeModel(kMethodCells);
  const double methodStep_us = cubeStepUs(method, timing);
  settlePull(method);
  const LatticeSnapshot methodSnapshot = snapshotOf(*method.solver, Eigen::Quaterniond::Identity());

  Json rows = Json::array();
  for (const int n : sizes) {
    const PaperRow* paper = paperRow(n);
    Json row;
    CubeModel model = makeCubeModel(n);
    const double step_us = n == kMethodCells ? methodStep_us : cubeStepUs(model, timing);
    CubeSurface cube(n);
    attachCubeSurface(cube, method.lattice);
    const double surface_us = surfaceUpdateUs(cube.surface, methodSnapshot, timing);
    const double total_us = methodStep_us + surface_us;

    GraspSettings settings;
    settings.lattice.cells = n;
    settings.lattice.cellSize_mm = buildRegion_mm / n;
    std::vector<double> builds_ms;
    // One cold start first (allocator, caches), then the timed ones.
    for (int rep = -1; rep < timing.repetitions; ++rep) {
      Grasp grasp(bvh, settings);
      const Clock::time_point t0 = Clock::now();
      const GraspStart start = grasp.begin(tip);
      const double ms = 1e-3 * elapsedUs(t0);
      if (start.status != GraspStatus::Started) {
        throw std::runtime_error("paperTables: the grasp on the sphere did not start at n = " +
                                 std::to_string(n));
      }
      if (rep >= 0) builds_ms.push_back(ms);
    }
    const double build_ms = median(builds_ms);

    row["n"] = n;
    row["cells"] = model.lattice.cellCount();
    row["nodes"] = model.lattice.nodeCount();
    row["springs"] = model.lattice.springs.size();  // unique node pairs, copies summed
    row["step_us"] = step_us;
    row["paper_step_ms"] = paperOrNull(paper, &PaperRow::step_ms);
    row["step_speedup"] = ratioOrNull(paper, &PaperRow::step_ms, step_us);
    row["surface_vertices"] = cube.vertices;
    row["surface_us"] = surface_us;
    row["paper_surface_ms"] = paperOrNull(paper, &PaperRow::surface_ms);
    row["surface_speedup"] = ratioOrNull(paper, &PaperRow::surface_ms, surface_us);
    row["total_us"] = total_us;
    row["paper_total_ms"] = paperOrNull(paper, &PaperRow::total_ms);
    row["total_speedup"] = ratioOrNull(paper, &PaperRow::total_ms, total_us);
    row["build_ms"] = build_ms;
    row["paper_build_ms"] = paperOrNull(paper, &PaperRow::build_ms);
    row["build_speedup"] = paper == nullptr ? Json(nullptr) : Json(paper->build_ms / build_ms);
    rows.push_back(row);
  }
  return {{"rows", rows}, {"repetitions", timing.repetitions}, {"quick", options.quick}};
}

nlohmann::json conventionalVsMethod(const BenchOptions& options) {
  const Timing timing = timingFor(options);
  const std::vector<int> sizes =
      options.quick ? std::vector<int>{4, 8} : std::vector<int>{4, 8, 16};

  CubeModel method = makeCubeModel(kMethodCells);
  const double methodStep_us = cubeStepUs(method, timing);
  const Eigen::Vector3d methodForce = settlePull(method);
  const LatticeSnapshot methodSnapshot = snapshotOf(*method.solver, Eigen::Quaterniond::Identity());

  Json rows = Json::array();
  for (const int n : sizes) {
    CubeModel conventional = makeCubeModel(n);
    const double conventionalStep_us = cubeStepUs(conventional, timing);
    const Eigen::Vector3d conventionalForce = settlePull(conventional);

    CubeSurface cube(n);
    attachCubeSurface(cube, method.lattice);
    const double surface_us = surfaceUpdateUs(cube.surface, methodSnapshot, timing);

    // The error of the method's surface, on one scene: the cube pulled 10 mm up at its top
    // centre and settled (static equilibrium) in both models. The conventional model's
    // surface is its own surface nodes: the 6 n^2 + 2 vertices of the n-resolution cube mesh
    // sit on them, so vertex v is at its node's settled position. The method's surface is the
    // same vertices interpolated by the Coons patches of the settled 4^3 lattice. The error is
    // the distance between the two positions of each vertex, RMS and max over all vertices
    // [mm]; at n = 4 both are the same lattice and it vanishes.
    const Lattice& fine = conventional.lattice;
    const Eigen::Matrix3Xd& rest = cube.surface.mesh().positions();
    double sumSquares = 0.0;
    double largest = 0.0;
    for (Eigen::Index v = 0; v < rest.cols(); ++v) {
      const Eigen::Vector3d u = (rest.col(v) - fine.grid.origin) / fine.grid.cellSize;
      const Eigen::Vector3i g(static_cast<int>(std::lround(u.x())),
                              static_cast<int>(std::lround(u.y())),
                              static_cast<int>(std::lround(u.z())));
      const int node = fine.nodeAt(g);
      if (node < 0) throw std::logic_error("conventionalVsMethod: a vertex off the lattice");
      const double d =
          (conventional.solver->positions().col(node) - cube.surface.positions().col(v)).norm();
      sumSquares += d * d;
      largest = std::max(largest, d);
    }
    const double rms = std::sqrt(sumSquares / static_cast<double>(rest.cols()));

    const double methodTotal_us = methodStep_us + surface_us;
    Json row;
    row["N"] = n;
    row["conventional_step_us"] = conventionalStep_us;
    row["method_step_us"] = methodTotal_us;
    row["speedup"] = conventionalStep_us / methodTotal_us;
    row["surface_rms_mm"] = rms;
    row["surface_max_mm"] = largest;
    // |force on the hand| [mN]; by symmetry it lies along the pull.
    row["force_conventional_mN"] = conventionalForce.norm();
    row["force_method_mN"] = methodForce.norm();
    row["force_rel_diff"] = (methodForce - conventionalForce).norm() / conventionalForce.norm();
    rows.push_back(row);
  }
  return {{"rows", rows}};
}

namespace {

struct OrganScene {
  std::string name;
  TriangleMesh mesh;
  GraspSettings settings;
};

// The built-in liver with its catalog entry's material and cell size; the paper's 45 mm
// sphere with the default settings if the catalog cannot give it.
OrganScene organScene() {
  OrganScene scene;
  try {
    const organs::OrganCatalog catalog = organs::OrganCatalog::standard();
    if (const organs::OrganEntry* entry = catalog.find("liver")) {
      scene.mesh = organs::loadEntryMesh(*entry).mesh;
      organs::applyMaterial(*entry, scene.settings, core::GraspModel::Paper);
      scene.name = entry->name;
      return scene;
    }
  } catch (const std::exception&) {
    // Fall through to the sphere.
  }
  scene.name = "sphere";
  scene.mesh = makeSphere(45.0, 24);
  scene.settings = GraspSettings{};
  scene.settings.support = {true, -40.0};  // the catalog sphere's
  return scene;
}

// What holds a model of the organ in place.
std::string heldBy(const GraspSettings& settings, BuildStatus status) {
  if (settings.lattice.boundary == RegionBoundary::Graded && settings.support.below) {
    char text[64];
    std::snprintf(text, sizeof text, "support glued (z <= %.1f mm)", settings.support.z_mm);
    return text;
  }
  return status == BuildStatus::WholeObject ? "far side anchored" : "region faces fixed";
}

// One model of the organ: the grasp's lattice and the surface it carries, timed.
Json measureGrasp(const MeshBvh& bvh, const TriangleMesh& mesh, const GraspSettings& settings,
                  const Pose& tip, const Timing& timing) {
  Grasp grasp(bvh, settings);
  const GraspStart start = grasp.begin(tip);
  if (start.status != GraspStatus::Started) {
    throw std::runtime_error("localVsWhole: the grasp did not start");
  }
  long tick = 0;
  const double step_us = medianCallUs(
      [&] {
        Pose moved = tip;
        moved.position += fingerOffset(tick++);
        grasp.step(moved);
      },
      timing);
  // The surface in the shape the timed motion left the lattice in, subdivided and
  // interpolated as the product does (Coons, the marked triangles only).
  LatticeSnapshot snapshot;
  grasp.snapshot(snapshot);
  SurfaceModel surface(mesh);
  const SurfaceAttach attach =
      surface.attach(grasp.lattice(), start.build.marked, Interpolant::Coons, true);
  const double surface_us = surfaceUpdateUs(surface, snapshot, timing);
  return {{"cells", grasp.lattice().cellCount()},
          {"nodes", grasp.lattice().nodeCount()},
          {"fixed_nodes", grasp.lattice().fixedCount()},
          // A lattice that holds the whole organ has no cut faces to fix: the builder anchors
          // its far side instead, which is then what holds the organ.
          {"held_by", heldBy(settings, start.build.status)},
          {"step_us", step_us},
          {"surface_vertices", attach.movedVertices},
          {"surface_us", surface_us}};
}

// The force on the hand [mN] at the static equilibrium of a pull of kForcePull_mm along +z
// (out of the organ at its most anterior point), on a fresh grasp: the timed motion's history
// must not enter the comparison. CG converged well past what a hand feels, as a reference.
constexpr double kForcePull_mm = 1.0;

Json measureForce(const MeshBvh& bvh, const GraspSettings& settings, const Pose& tip) {
  GraspSettings s = settings;
  s.solver.cgTolerance = 1e-9;
  s.solver.maxCgIterations = 20000;
  Grasp grasp(bvh, s);
  if (grasp.begin(tip).status != GraspStatus::Started) {
    throw std::runtime_error("localVsWhole: the grasp did not start");
  }
  Pose pulled = tip;
  pulled.position.z() += kForcePull_mm;
  const Wrench wrench = grasp.settle(pulled);
  return {{"force_mN", wrench.force.norm()},
          {"force_z_mN", wrench.force.z()},
          {"settled", grasp.lastStepStatus() == StepStatus::Ok}};
}

}  // namespace

nlohmann::json localVsWhole(const BenchOptions& options) {
  const Timing timing = timingFor(options);
  const OrganScene scene = organScene();
  const MeshBvh bvh(scene.mesh);

  // Grasp the most anterior point (largest z), the tip 1 mm above it.
  const Eigen::Matrix3Xd& p = scene.mesh.positions();
  Eigen::Index top = 0;
  p.row(2).maxCoeff(&top);
  Pose tip;
  tip.position = p.col(top) + Eigen::Vector3d(0.0, 0.0, 1.0);

  // The whole organ: a region centred on the same operation point (so on the same grid) wide
  // enough to hold every vertex, a cell to spare on each side, at the entry's cell size.
  const double L = scene.settings.lattice.cellSize_mm;
  const double reach_mm = (p.colwise() - p.col(top)).cwiseAbs().maxCoeff();
  GraspSettings whole = scene.settings;
  whole.lattice.cells = 2 * (static_cast<int>(std::ceil(reach_mm / L)) + 1);

  // That lattice cuts no face of the organ, so the builder anchors its far side, and a pull
  // mostly swings the organ about the anchor. The force's reference is the whole organ held as
  // the scene holds it: the same cells, as one graded level widened to hold the organ (so no
  // region faces), glued by the catalog's support.
  GraspSettings held = whole;
  held.lattice.boundary = RegionBoundary::Graded;
  held.lattice.maxLevels = 1;
  held.gradedCells = 4 * ((whole.lattice.cells + 3) / 4);

  Json local = measureGrasp(bvh, scene.mesh, scene.settings, tip, timing);
  Json all = measureGrasp(bvh, scene.mesh, whole, tip, timing);
  Json supported = measureGrasp(bvh, scene.mesh, held, tip, timing);
  local.update(measureForce(bvh, scene.settings, tip));
  all.update(measureForce(bvh, whole, tip));
  supported.update(measureForce(bvh, held, tip));
  const double local_mN = local["force_mN"].get<double>();
  // The error the local model makes, signed: + is stiffer than the whole organ.
  auto differencePct = [local_mN](const Json& other) {
    const double other_mN = other["force_mN"].get<double>();
    return 100.0 * (local_mN - other_mN) / other_mN;
  };
  return {{"organ", scene.name},
          {"triangles", scene.mesh.triangleCount()},
          {"pull_mm", kForcePull_mm},
          {"local", local},
          {"whole", all},
          {"whole_supported", supported},
          {"step_speedup", all["step_us"].get<double>() / local["step_us"].get<double>()},
          {"surface_speedup", all["surface_us"].get<double>() / local["surface_us"].get<double>()},
          {"force_diff_pct", differencePct(supported)},
          {"force_diff_anchored_pct", differencePct(all)}};
}

}  // namespace palpa::app::bench
