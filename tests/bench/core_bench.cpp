// Core benchmarks: the spring-model cycle against the first column of the paper's Table 1,
// and the grasp start (nearest point, walk, cells, springs, solver set-up) on a 100k-triangle
// mesh against Table 2. Run: scripts/run bench, or build/bin/palpa_core_bench.
#include <benchmark/benchmark.h>

#include <cmath>

#include "../core/lattice_fixtures.h"
#include "palpa/core/finger_coupling.h"
#include "palpa/core/grasp.h"
#include "palpa/core/lattice_solver.h"
#include "palpa/core/procedural_shapes.h"

namespace {

using namespace palpa::core;

// One haptic tick on a full n^3 block (the paper's cube model): bottom fixed, the finger at
// the top centre moving on a slow circle, so that every step has work to do.
void stepBlock(benchmark::State& state, Integrator integrator) {
  const int n = static_cast<int>(state.range(0));
  const double L = 10.0;
  const Lattice lattice = palpa::test::makeBlock(n, L, 5.0);
  SolverSettings settings;
  settings.integrator = integrator;
  LatticeSolver solver(lattice, settings);
  Pose grasp;
  grasp.position = lattice.restPositions.col(lattice.operationNode);
  const FingerCoupling coupling(lattice, grasp, 15.0,
                                integrator == Integrator::ImplicitEuler ? 1.0 : 0.1);
  solver.setCoupling(coupling.nodes(), coupling.stiffness());
  long tick = 0;
  int iterations = 0;
  for (auto _ : state) {
    // The same 2 s of motion over and over, so that runs of any length see the same work.
    const double t = 1e-3 * static_cast<double>(tick++ % 2000);
    Pose finger = grasp;
    finger.position +=
        Eigen::Vector3d(2.0 * std::sin(3.0 * t), 2.0 * std::cos(3.0 * t) - 2.0, 3.0 * std::sin(t));
    solver.constrainNode(lattice.operationNode, finger.position);
    coupling.anchors(finger, solver.couplingAnchors());
    iterations += solver.step().iterations;
    benchmark::DoNotOptimize(solver.positions().data());
  }
  state.counters["cells"] = static_cast<double>(lattice.cellCount());
  state.counters["springs_unique"] = static_cast<double>(lattice.springs.size());
  state.counters["cg_iters"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  // The paper: 0.0625 ms per cell per spring-model cycle (Table 1).
  state.counters["paper_ms"] = 0.0625 * lattice.cellCount();
}

void BM_StepImplicit(benchmark::State& state) {
  stepBlock(state, Integrator::ImplicitEuler);
}
void BM_StepSymplectic(benchmark::State& state) {
  stepBlock(state, Integrator::SymplecticEuler);
}
BENCHMARK(BM_StepImplicit)->Arg(2)->Arg(4)->Arg(8)->Arg(16)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepSymplectic)->Arg(2)->Arg(4)->Arg(8)->Arg(16)->Unit(benchmark::kMicrosecond);

// Grasp start on the sphere of 99,372 triangles (12 * 91^2), args {n, region edge [mm]}:
// an 80 mm region whatever n, as in the paper's Table 2 (one object, finer and finer cells),
// and the default 40 mm region (4 cells of 10 mm).
void BM_GraspStart(benchmark::State& state) {
  static const TriangleMesh sphere = makeSphere(45.0, 91);
  static const MeshBvh bvh(sphere);
  const int n = static_cast<int>(state.range(0));
  GraspSettings settings;
  settings.lattice.cells = n;
  settings.lattice.cellSize_mm = static_cast<double>(state.range(1)) / n;
  Pose tip;
  tip.position = Eigen::Vector3d(10.0, 20.0, 45.0).normalized() * 46.0;
  for (auto _ : state) {
    Grasp grasp(bvh, settings);
    const GraspStart start = grasp.begin(tip);
    if (start.status != GraspStatus::Started) state.SkipWithError("grasp did not start");
    benchmark::DoNotOptimize(grasp.lattice().springs.data());
    state.counters["cells"] = grasp.lattice().cellCount();
    state.counters["marked_tris"] = start.build.markedTriangles;
  }
  state.counters["triangles"] = sphere.triangleCount();
  const double paper[] = {0, 0, 0.132, 0, 0.325, 0, 0, 0, 0.834, 0, 0, 0, 0, 0, 0, 0, 2.227};
  state.counters["paper_ms"] = 1000.0 * paper[n];
}
BENCHMARK(BM_GraspStart)
    ->Args({2, 80})
    ->Args({4, 80})
    ->Args({8, 80})
    ->Args({16, 80})
    ->Args({4, 40})
    ->Args({16, 40})
    ->Unit(benchmark::kMillisecond);

void BM_BvhBuild(benchmark::State& state) {
  const TriangleMesh sphere = makeSphere(45.0, 91);
  for (auto _ : state) {
    MeshBvh bvh(sphere);
    benchmark::DoNotOptimize(&bvh);
  }
}
BENCHMARK(BM_BvhBuild)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
