// Surface transfer benchmarks: interpolating a region of ~1 million triangles (the sphere of
// 12 * 289^2 triangles, all embedded in a 16^3 lattice around it) for each interpolant, on
// both cores. Reports ns per vertex and vertices per second; the paper managed 0.05 ms per
// vertex (20 thousand per second).
#include <benchmark/benchmark.h>

#include <cmath>
#include <numeric>

#include "palpa/core/lattice.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/core/surface_model.h"

namespace {

using namespace palpa::core;

struct Scene {
  Scene() : mesh(makeSphere(45.0, 289)) {
    RegionGrid grid;
    grid.cells = 16;
    grid.cellSize = 6.0;
    grid.origin = Eigen::Vector3d::Constant(-48.0);
    grid.operationNode = Eigen::Vector3i::Constant(8);
    std::vector<Eigen::Vector3i> cells;
    for (int id = 0; id < grid.cellCount(); ++id) cells.push_back(grid.cellAt(id));
    lattice = assembleLattice(grid, cells, 1.0, 1.06e-6);
    lattice.operationNode = lattice.nodeAt(grid.operationNode);
    std::vector<int> all(mesh.triangleCount());
    std::iota(all.begin(), all.end(), 0);
    marked = all;
    // A smooth deformation of the nodes: a bulge and a twist.
    snapshot.positions = lattice.restPositions;
    for (int n = 0; n < lattice.nodeCount(); ++n) {
      const Eigen::Vector3d p = lattice.restPositions.col(n);
      snapshot.positions.col(n) +=
          Eigen::Vector3d(0.1 * p.y(), -0.1 * p.x(), 5.0 * std::exp(-p.squaredNorm() / 2000.0));
    }
  }
  TriangleMesh mesh;
  Lattice lattice;
  std::vector<int> marked;
  LatticeSnapshot snapshot;
};

Scene& scene() {
  static Scene s;
  return s;
}

void interpolate(benchmark::State& state, Interpolant kind, int threads) {
  Scene& s = scene();
  SurfaceModel surface(s.mesh);
  const SurfaceAttach attach = surface.attach(s.lattice, s.marked, kind, false);
  ParallelFor pool(threads);
  double interpolationNs = 0.0;
  for (auto _ : state) {
    surface.update(s.snapshot, &pool);
    interpolationNs += surface.lastInterpolationNs();
    benchmark::DoNotOptimize(surface.positions().data());
  }
  const double vertices = attach.movedVertices;
  state.counters["vertices"] = vertices;
  state.counters["triangles"] = s.mesh.triangleCount();
  // The whole update (patches and normals) per vertex, and the patches alone.
  const double updates = vertices * static_cast<double>(state.iterations());
  state.counters["update_ns_per_vertex"] =
      benchmark::Counter(updates * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["interp_ns_per_vertex"] = interpolationNs / updates;
  state.counters["interp_Mvertices_per_s"] = 1e3 * updates / interpolationNs;
}

void BM_SurfaceCoons(benchmark::State& state) {
  interpolate(state, Interpolant::Coons, static_cast<int>(state.range(0)));
}
void BM_SurfaceCoonsPaper(benchmark::State& state) {
  interpolate(state, Interpolant::CoonsPaper, static_cast<int>(state.range(0)));
}
void BM_SurfaceTrilinear(benchmark::State& state) {
  interpolate(state, Interpolant::Trilinear, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_SurfaceCoons)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SurfaceCoonsPaper)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SurfaceTrilinear)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
