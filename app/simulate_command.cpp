#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "commands.h"
#include "json_file.h"
#include "organ_options.h"
#include "palpa/core/grasp.h"
#include "palpa/core/load_error.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/core/surface_follower.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/trajectory.h"
#include "palpa/organs/mesh_loader.h"
#include "palpa/organs/mesh_writer.h"

namespace palpa::app {
namespace {

using nlohmann::json;

struct SimulateOptions {
  std::string organ = "sphere";
  double resolution = 0.0;
  MeshSourceOptions source;
  std::string trajectory;
  std::string script;
  core::GraspSettings grasp;
  core::GraspModel model = core::GraspModel::Tissue;
  std::optional<double> supportBelow_mm;
  std::string integrator = "implicit";
  std::string jsonPath;
  std::string latticePath;
  core::Interpolant interpolant = core::Interpolant::Coons;
  std::string surfacePath;
  int surfaceEvery_ms = 0;
  bool quiet = false;
};

// `out.vtp` and 12 -> `out_000012.vtp`.
std::string numbered(const std::string& path, int index) {
  const std::filesystem::path p(path);
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "_%06d", index);
  return (p.parent_path() / (p.stem().string() + suffix + p.extension().string())).string();
}

json vec(const Eigen::Vector3d& v) {
  return json::array({v.x(), v.y(), v.z()});
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  const size_t k = static_cast<size_t>(std::ceil(p * static_cast<double>(values.size()))) - 1;
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

json latticeDump(const core::Grasp& grasp) {
  const core::Lattice& lattice = grasp.lattice();
  json nodes = json::array();
  for (int n = 0; n < lattice.nodeCount(); ++n) nodes.push_back(vec(lattice.restPositions.col(n)));
  json springs = json::array();
  for (const core::Spring& s : lattice.springs) {
    springs.push_back(json::array({s.i, s.j, s.stiffness, s.restLength}));
  }
  json fixed = json::array();
  for (int n = 0; n < lattice.nodeCount(); ++n) {
    if (lattice.fixed[n]) fixed.push_back(n);
  }
  json coupling = json::array();
  for (size_t c = 0; c < grasp.coupling().nodes().size(); ++c) {
    coupling.push_back(json::array({grasp.coupling().nodes()[c], grasp.coupling().stiffness()[c]}));
  }
  const core::Pose& pose = grasp.graspPose();
  return {{"units", {{"length", "mm"}, {"stiffness", "mN/mm"}, {"force", "mN"}}},
          {"cell_size_mm", lattice.grid.cellSize},
          {"spring_constant_mNpmm", lattice.springConstant},
          {"nodes", nodes},
          {"springs", springs},
          {"fixed", fixed},
          {"operation_node", lattice.operationNode},
          {"coupling", coupling},
          {"grasp_pose",
           {{"position", vec(pose.position)},
            {"orientation", json::array({pose.orientation.w(), pose.orientation.x(),
                                         pose.orientation.y(), pose.orientation.z()})}}}};
}

// The catalog's material and lattice, with the flags that were given on top.
core::GraspSettings graspSettings(const SimulateOptions& o, const organs::OrganEntry& entry,
                                  const CLI::App& cmd) {
  core::GraspSettings g = o.grasp;
  organs::applyMaterial(entry, g, o.model);
  auto given = [&](const char* flag) { return cmd.get_option(flag)->count() > 0; };
  if (given("--grip")) g.grip = o.grasp.grip;
  if (given("--boundary")) g.lattice.boundary = o.grasp.lattice.boundary;
  if (given("--springs")) g.lattice.springLaw = o.grasp.lattice.springLaw;
  if (given("--E")) g.youngsModulus_kPa = o.grasp.youngsModulus_kPa;
  if (given("--density")) g.lattice.density_kgpmm3 = o.grasp.lattice.density_kgpmm3;
  if (given("--damping")) g.solver.damping_per_s = o.grasp.solver.damping_per_s;
  if (given("--r0")) g.r0_mm = o.grasp.r0_mm;
  if (given("--alpha")) g.alpha = o.grasp.alpha;
  if (given("--cell-size")) g.lattice.cellSize_mm = o.grasp.lattice.cellSize_mm;
  if (given("--cells")) g.lattice.cells = o.grasp.lattice.cells;
  if (given("--nu")) g.poissonRatio = o.grasp.poissonRatio;
  if (o.supportBelow_mm) g.support = {true, *o.supportBelow_mm};
  g.solver.integrator = o.integrator == "symplectic" ? core::Integrator::SymplecticEuler
                                                     : core::Integrator::ImplicitEuler;
  return g;
}

int runSimulate(SimulateOptions o, const CLI::App& cmd) {
  if (o.trajectory.empty() == o.script.empty()) {
    std::fprintf(stderr,
                 "palpa simulate: give one of --trajectory FILE.csv or --script FILE.json\n");
    return 2;
  }
  const haptics::Trajectory trajectory = o.script.empty() ? haptics::Trajectory::load(o.trajectory)
                                                          : haptics::loadKeyframeScript(o.script);
  const ResolvedOrgan organ = resolveOrgan(o.organ, o.source, o.resolution);
  o.grasp = graspSettings(o, organ.entry, cmd);
  core::TriangleMesh mesh = organ.mesh.mesh;
  auto bvh = std::make_unique<core::MeshBvh>(mesh);
  auto grasp = std::make_unique<core::Grasp>(*bvh, o.grasp);
  // One surface across the run's grasps: each attaches from the organ at rest (the grasps'
  // marked triangles are ids into it), keyed on the snapshot's grasp id.
  core::SurfaceFollower surface(mesh, o.interpolant);
  core::ParallelFor pool(2);
  core::LatticeSnapshot snapshot;
  std::uint64_t graspId = 0;
  std::vector<int> marked;  // the held grasp's region triangles
  std::vector<double> interpNs;
  json surfaceStats = {{"vertices", mesh.vertexCount()},
                       {"vertices_moved", 0},
                       {"subdivided_triangles", 0},
                       {"interp_ns_per_vertex", 0.0}};
  int seriesIndex = 0;
  bool wroteFinal = false;
  // Moves the surface to the lattice's current state, keeping the interpolation's time.
  auto updateSurface = [&] {
    grasp->snapshot(snapshot);
    snapshot.graspId = graspId;
    surface.follow(snapshot, grasp->lattice(), marked, &pool);
    const core::SurfaceModel& model = surface.surface();
    if (!model.movedVertices().empty()) {
      interpNs.push_back(model.lastInterpolationNs() / model.movedVertices().size());
    }
  };
  auto writeSurfaceTo = [&](const std::string& path) {
    organs::writeSurface(path, surface.mesh(), surface.positions(), surface.normals());
  };

  const double dt = o.grasp.solver.timeStep_s;
  const long steps = std::lround((trajectory.endTime() - trajectory.startTime()) / dt);
  json samples = json::array();
  json grasps = json::array();
  json lattice = nullptr;
  json lastDump = nullptr;
  std::vector<double> stepMicros;
  stepMicros.reserve(static_cast<size_t>(steps) + 1);
  std::vector<double> cgIterations;  // per step, beside its time
  cgIterations.reserve(static_cast<size_t>(steps) + 1);
  bool held = false;
  int nonFinite = 0;
  if (!o.quiet) {
    std::printf("organ %s: %d triangles (%s); E = %.3g kPa (%s calibration), cells %d x %.3g mm\n",
                organ.entry.name.c_str(), mesh.triangleCount(),
                organs::describeRepair(organ.mesh.repair).c_str(), o.grasp.youngsModulus_kPa,
                o.grasp.calibration == core::Calibration::Lattice ? "lattice" : "paper",
                o.grasp.lattice.cells, o.grasp.lattice.cellSize_mm);
  }
  for (long k = 0; k <= steps; ++k) {
    const double t = trajectory.startTime() + static_cast<double>(k) * dt;
    const haptics::TrajectorySample input = trajectory.sample(t);
    if (input.button && !held) {
      const core::GraspStart start = grasp->begin(input.pose);
      held = true;
      if (start.status != core::GraspStatus::Started) {
        std::fprintf(stderr, "t = %.3f s: grasp ignored: %s (tip %.2f mm from the surface)\n", t,
                     start.status == core::GraspStatus::NoContact
                         ? "no surface within the capture distance"
                         : "the region holds no usable lattice",
                     start.distance_mm);
        grasps.push_back({{"t", t}, {"status", "ignored"}, {"distance_mm", start.distance_mm}});
      } else {
        const core::Lattice& l = grasp->lattice();
        lattice = {{"cells", l.cellCount()},
                   {"nodes", l.nodeCount()},
                   {"springs", l.laidSpringCount()},
                   {"unique_springs", l.springs.size()},
                   {"fixed_nodes", l.fixedCount()},
                   {"coupled_nodes", grasp->coupling().nodes().size()},
                   {"cell_size_mm", l.grid.cellSize},
                   {"spring_constant_mNpmm", l.springConstant},
                   {"effective_E_kPa", core::effectiveModulus(l.springConstant, l.grid.cellSize)},
                   {"levels", start.build.levels},
                   {"hanging_nodes", start.build.hangingNodes},
                   {"volume_modulus_kPa", l.volumeModulus_kPa},
                   {"grip_points", grasp->gripBond().pointCount()},
                   {"support_points", grasp->supportBond().pointCount()},
                   {"build_ms", start.build_ms}};
        snapshot.positions.resize(3, l.nodeCount());
        marked = start.build.marked;
        ++graspId;
        updateSurface();
        const core::SurfaceAttach& attached = surface.lastAttach();
        surfaceStats["vertices"] = surface.mesh().vertexCount();
        surfaceStats["vertices_moved"] = attached.movedVertices;
        surfaceStats["subdivided_triangles"] = attached.subdividedTriangles;
        grasps.push_back({{"t", t},
                          {"status", "started"},
                          {"operation_point", vec(grasp->graspPose().position)},
                          {"whole_object", start.build.status == core::BuildStatus::WholeObject}});
        if (!o.quiet) {
          std::printf(
              "t = %.3f s: grasp at (%.1f, %.1f, %.1f) mm: %d cells, %d nodes, %d springs "
              "(%zu unique), %d fixed, built in %.2f ms\n",
              t, grasp->graspPose().position.x(), grasp->graspPose().position.y(),
              grasp->graspPose().position.z(), l.cellCount(), l.nodeCount(), l.laidSpringCount(),
              l.springs.size(), l.fixedCount(), start.build_ms);
          std::printf("      t [s]   |F| [N]   Fx [N]   Fy [N]   Fz [N]  |T| [N*mm]\n");
        }
      }
    } else if (!input.button && held) {
      held = false;
      if (grasp->state() == core::GraspState::Holding) {
        if (!o.latticePath.empty()) lastDump = latticeDump(*grasp);
        // The deformed surface at the end of the pull, before letting go.
        updateSurface();
        if (!o.surfacePath.empty()) {
          writeSurfaceTo(o.surfacePath);
          wroteFinal = true;
        }
        grasp->release();
        if (o.grasp.release == core::ReleaseMode::Plastic) {
          // The kept shape is the organ from now on: the next grasp starts from it.
          surface.adoptCurrentShape();
          mesh = surface.mesh();
          bvh = std::make_unique<core::MeshBvh>(mesh);
          grasp = std::make_unique<core::Grasp>(*bvh, o.grasp);
        }
        if (!o.quiet) std::printf("t = %.3f s: released\n", t);
      }
    }
    if (grasp->state() == core::GraspState::Idle) continue;
    const bool holding = grasp->state() == core::GraspState::Holding;
    const auto t0 = std::chrono::steady_clock::now();
    const core::Wrench w = grasp->step(input.pose);
    const auto t1 = std::chrono::steady_clock::now();
    stepMicros.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    cgIterations.push_back(grasp->lastStep().iterations);
    if (grasp->lastStepStatus() == core::StepStatus::NonFinite) ++nonFinite;
    const bool relaxed = !holding && grasp->state() == core::GraspState::Idle;
    if (relaxed || (o.surfaceEvery_ms > 0 && k % o.surfaceEvery_ms == 0)) updateSurface();
    if (o.surfaceEvery_ms > 0 && k % o.surfaceEvery_ms == 0 && !o.surfacePath.empty()) {
      writeSurfaceTo(numbered(o.surfacePath, seriesIndex++));
    }
    if (!holding) continue;
    samples.push_back({{"t", t}, {"force_mN", vec(w.force)}, {"torque_mNmm", vec(w.torque)}});
    if (!o.quiet && k % 100 == 0) {
      std::printf("  %9.3f  %8.4f %8.4f %8.4f %8.4f  %9.4f\n", t, w.force.norm() / 1000.0,
                  w.force.x() / 1000.0, w.force.y() / 1000.0, w.force.z() / 1000.0,
                  w.torque.norm() / 1000.0);
    }
  }
  if (grasp->state() == core::GraspState::Holding) {
    if (!o.latticePath.empty()) lastDump = latticeDump(*grasp);
    updateSurface();
  }
  if (!o.surfacePath.empty() && !wroteFinal) writeSurfaceTo(o.surfacePath);
  if (!interpNs.empty()) surfaceStats["interp_ns_per_vertex"] = percentile(interpNs, 0.5);
  const json timing = {
      {"step_us",
       {{"p50", percentile(stepMicros, 0.5)},
        {"p99", percentile(stepMicros, 0.99)},
        {"max",
         stepMicros.empty() ? 0.0 : *std::max_element(stepMicros.begin(), stepMicros.end())}}},
      {"cg_iterations",
       {{"p50", percentile(cgIterations, 0.5)}, {"p99", percentile(cgIterations, 0.99)}}},
      {"steps", stepMicros.size()}};
  if (!o.quiet) {
    std::printf(
        "step time: p50 %.1f us, p99 %.1f us, max %.1f us over %zu steps (CG iterations p50 "
        "%.0f, p99 %.0f)\n",
        timing["step_us"]["p50"].get<double>(), timing["step_us"]["p99"].get<double>(),
        timing["step_us"]["max"].get<double>(), stepMicros.size(),
        timing["cg_iterations"]["p50"].get<double>(), timing["cg_iterations"]["p99"].get<double>());
  }
  if (nonFinite > 0) std::fprintf(stderr, "warning: %d steps gave non-finite state\n", nonFinite);
  if (!o.jsonPath.empty()) {
    writeJsonFile(o.jsonPath, {{"organ", o.organ},
                               {"material",
                                {{"name", organ.entry.name},
                                 {"from_catalog", organ.fromCatalog},
                                 {"E_kPa", o.grasp.youngsModulus_kPa},
                                 {"density_kg_m3", o.grasp.lattice.density_kgpmm3 * 1e9},
                                 {"damping_per_s", o.grasp.solver.damping_per_s},
                                 {"r0_mm", o.grasp.r0_mm},
                                 {"alpha", o.grasp.alpha},
                                 {"cell_size_mm", o.grasp.lattice.cellSize_mm},
                                 {"region_cells", o.grasp.lattice.cells},
                                 {"source", organ.entry.source}}},
                               {"mesh",
                                {{"reader", organ.mesh.reader},
                                 {"mm_per_unit", organ.mesh.mmPerUnit},
                                 {"repair", organs::describeRepair(organ.mesh.repair)},
                                 {"triangles", mesh.triangleCount()}}},
                               {"lattice", lattice},
                               {"grasps", grasps},
                               {"samples", samples},
                               {"timing", timing},
                               {"surface", surfaceStats},
                               {"non_finite_steps", nonFinite}});
  }
  if (!o.latticePath.empty()) {
    if (lastDump.is_null()) {
      std::fprintf(stderr, "palpa: no grasp took place, so there is no lattice to dump\n");
      return 1;
    }
    writeJsonFile(o.latticePath, lastDump);
  }
  return nonFinite > 0 ? 3 : 0;
}

}  // namespace

Action addSimulateCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Step a scripted stylus trajectory through the grasp model at 1 kHz");
  auto o = std::make_shared<SimulateOptions>();
  cmd->add_option("--organ", o->organ,
                  "an organ of the catalog (palpa organs list) or a mesh file; the catalog's "
                  "material applies unless the flags below override it")
      ->capture_default_str();
  cmd->add_option("--resolution", o->resolution,
                  "built-in shapes: divisions per cube-face edge (sphere, cube; 24) or the voxel "
                  "size [mm] (organs)")
      ->check(CLI::Range(0.25, 2000.0));
  addMeshSourceOptions(cmd, o->source);
  CLI::Option* csv =
      cmd->add_option("--trajectory", o->trajectory, "CSV: t,x,y,z,qw,qx,qy,qz,button");
  cmd->add_option("--script", o->script,
                  "JSON keyframes: grasp_at_mm, move_mm, twist_deg, hold_s, release")
      ->excludes(csv);
  cmd->add_option("--cell-size", o->grasp.lattice.cellSize_mm, "lattice cell edge L [mm]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--cells", o->grasp.lattice.cells, "n, for an n x n x n region")
      ->capture_default_str()
      ->check(CLI::Range(2, 64));
  cmd->add_option("--E", o->grasp.youngsModulus_kPa, "Young's modulus [kPa]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--r0", o->grasp.r0_mm, "finger reach r0 of the coupling springs [mm]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--alpha", o->grasp.alpha, "coupling constant alpha [kg/(s^2 mm^3)]")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--density", o->grasp.lattice.density_kgpmm3, "tissue density [kg/mm^3]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--damping", o->grasp.solver.damping_per_s, "mass damping [1/s]")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--capture", o->grasp.captureDistance_mm, "capture distance [mm]")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--calibration", o->grasp.calibration, "spring constant from E")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, core::Calibration>{{"lattice", core::Calibration::Lattice},
                                                   {"paper", core::Calibration::Paper}},
          CLI::ignore_case))
      ->default_str("lattice");
  cmd->add_option("--selection", o->grasp.lattice.selection, "how the surface region is chosen")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, core::SelectionMode>{{"walk", core::SelectionMode::Walk},
                                                     {"distance", core::SelectionMode::Distance}},
          CLI::ignore_case))
      ->default_str("walk");
  cmd->add_option("--release", o->grasp.release, "what the tissue does when let go")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, core::ReleaseMode>{{"elastic", core::ReleaseMode::Elastic},
                                                   {"plastic", core::ReleaseMode::Plastic}},
          CLI::ignore_case))
      ->default_str("elastic");
  cmd->add_option("--release-ramp", o->grasp.releaseRamp_s,
                  "the jaws let go over this time [s]; 0: at once")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  addModelOption(cmd, o->model);
  cmd->add_option("--grip", o->grasp.grip, "how the tool holds the tissue")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, core::GripMode>{{"jaw", core::GripMode::Jaw},
                                                {"paper", core::GripMode::Coupling}},
          CLI::ignore_case))
      ->default_str("from --model");
  cmd->add_option("--jaw-radius", o->grasp.jawRadius_mm,
                  "the jaws' footprint: the surface within this of the grasp point [mm]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--boundary", o->grasp.lattice.boundary,
                  "what holds the lattice at the region's edge")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, core::RegionBoundary>{{"graded", core::RegionBoundary::Graded},
                                                      {"fixed", core::RegionBoundary::Fixed}},
          CLI::ignore_case))
      ->default_str("from --model");
  cmd->add_option("--springs", o->grasp.lattice.springLaw, "the springs' force law")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, core::SpringLaw>{{"hooke", core::SpringLaw::Hooke},
                                                 {"log", core::SpringLaw::Logarithmic}},
          CLI::ignore_case))
      ->default_str("from --model");
  cmd->add_option("--nu", o->grasp.poissonRatio,
                  "Poisson's ratio (0.2 to 0.495; default the catalog's, or 0.45)")
      ->check(CLI::Range(core::kMinPoissonRatio, core::kMaxPoissonRatio));
  cmd->add_option("--support-below", o->supportBelow_mm,
                  "glue the organ's surface whose z is at most this [mm]")
      ->check(CLI::Validator(
          [](std::string& text) {
            const double z = std::strtod(text.c_str(), nullptr);
            return std::isfinite(z) ? std::string() : "must be a finite height [mm]";
          },
          "MM"));
  cmd->add_option("--integrator", o->integrator, "implicit (default) or symplectic")
      ->check(CLI::IsMember({"implicit", "symplectic"}))
      ->capture_default_str();
  cmd->add_option("--interp", o->interpolant, "how the surface follows the lattice")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, core::Interpolant>{{"coons", core::Interpolant::Coons},
                                                   {"coons-paper", core::Interpolant::CoonsPaper},
                                                   {"trilinear", core::Interpolant::Trilinear}},
          CLI::ignore_case))
      ->default_str("coons");
  cmd->add_option("--surface-out", o->surfacePath,
                  "write the deformed surface (.vtp .obj .stl) at the end of the pull");
  cmd->add_option("--surface-every", o->surfaceEvery_ms,
                  "also write a numbered series, one surface every this many ms")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--json", o->jsonPath, "write lattice, samples and timing as JSON");
  cmd->add_option("--dump-lattice", o->latticePath, "write the last grasp's lattice as JSON");
  cmd->add_flag("--quiet", o->quiet, "print nothing but errors");
  return [o, cmd] { return runSimulate(*o, *cmd); };
}

}  // namespace palpa::app
