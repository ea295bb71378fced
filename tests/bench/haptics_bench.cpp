// The servo tick's own cost in each tool state, on the paper's sphere (45 mm, 3456 triangles),
// and how long a lattice built beside the loop takes to be handed over. The loop's period
// under load is `palpa servo-check --render`.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "palpa/core/procedural_shapes.h"
#include "palpa/haptics/servo_loop.h"

namespace palpa::haptics {
namespace {

class FixedDevice final : public Device {
 public:
  const DeviceInfo& info() const noexcept override { return m_info; }
  bool read(DeviceState& out) noexcept override {
    out = state;
    state.time_s += 1e-3;
    return true;
  }
  void setWrench(const core::Wrench& w) noexcept override { benchmark::DoNotOptimize(w); }
  DeviceState state;

 private:
  DeviceInfo m_info = phantomPremium15_6Dof();
};

struct Scene {
  core::TriangleMesh mesh = core::makeSphere(45.0, 24);
  core::MeshBvh bvh{mesh};
};

ToolSettings inlineTools(ToolMode mode) {
  ToolSettings t;
  t.mode = mode;
  t.buildBeside = false;
  return t;
}

// The tip hovering 2 mm above the surface: the contact test (closest point and winding
// number) runs every tick.
void BM_TickFreeNearTheSurface(benchmark::State& state) {
  Scene scene;
  FixedDevice device;
  device.state.pose.position = Eigen::Vector3d(0, 0, 47.0);
  ServoLoop loop(device, scene.bvh, inlineTools(ToolMode::Grasp));
  for (auto _ : state) loop.tick();
}
BENCHMARK(BM_TickFreeNearTheSurface);

// Holding a grasp 5 mm pulled: the lattice step, the wrench, safety, both hand-offs.
void BM_TickGrasping(benchmark::State& state) {
  Scene scene;
  FixedDevice device;
  device.state.pose.position = Eigen::Vector3d(0, 0, 46.0);
  device.state.buttons = 1;
  ServoLoop loop(device, scene.bvh, inlineTools(ToolMode::Grasp));
  loop.tick();
  device.state.pose.position.z() = 51.0;
  for (int k = 0; k < 200; ++k) loop.tick();
  std::size_t n = 0;
  ServoSample sink[256];
  for (auto _ : state) {
    loop.tick();
    if (++n % 256 == 0) loop.samples().pop(sink, 256);
  }
}
BENCHMARK(BM_TickGrasping);

// Pressing the probe 5 mm in.
void BM_TickProbing(benchmark::State& state) {
  Scene scene;
  FixedDevice device;
  device.state.pose.position = Eigen::Vector3d(0, 0, 46.0);
  ServoLoop loop(device, scene.bvh, inlineTools(ToolMode::Probe));
  for (int k = 0; k <= 60; ++k) {
    device.state.pose.position.z() = 46.0 - 0.1 * k;
    loop.tick();
  }
  std::size_t n = 0;
  ServoSample sink[256];
  for (auto _ : state) {
    loop.tick();
    if (++n % 256 == 0) loop.samples().pop(sink, 256);
  }
  state.counters["probing"] = loop.tools().state() == ToolState::Probing;
}
BENCHMARK(BM_TickProbing);

// The tissue model's probe (the catalog's sphere: jaw bond, graded lattice glued below
// z = -40), pressed 4 mm in and held, or sweeping 60 mm of arc across the top and back at
// 30 mm/s, sliding in the friction cone (closest point, normal and the footprint embedded
// afresh on the ticks it slides).
void BM_TickProbingTissue(benchmark::State& state) {
  const bool sweep = state.range(0) != 0;
  Scene scene;
  FixedDevice device;
  ToolSettings settings = inlineTools(ToolMode::Probe);
  core::applyModel(core::GraspModel::Tissue, core::kTissuePoissonRatio, settings.grasp);
  settings.grasp.support = {true, -40.0};
  auto onArc = [](double s, double r) {
    return Eigen::Vector3d(r * std::sin(s / 45.0), 0.0, r * std::cos(s / 45.0));
  };
  ServoLoop loop(device, scene.bvh, settings);
  for (int k = 0; k <= 200; ++k) {
    device.state.pose.position = onArc(-30.0, 46.0 - 5.0 * k / 200.0);
    loop.tick();
  }
  for (int k = 0; k < 200; ++k) loop.tick();
  std::size_t n = 0;
  ServoSample sink[256];
  double s = -30.0, ds = 0.03;  // [mm] of arc, per tick
  for (auto _ : state) {
    if (sweep) {
      if (s + ds > 30.0 || s + ds < -30.0) ds = -ds;
      s += ds;
      device.state.pose.position = onArc(s, 41.0);
    }
    loop.tick();
    if (++n % 256 == 0) loop.samples().pop(sink, 256);
  }
  state.counters["probing"] = loop.tools().state() == ToolState::Probing;
}
BENCHMARK(BM_TickProbingTissue)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// From the button closing to the lattice being handed over by the builder thread, ticking
// every 50 us: the wall time a grasp waits, not the servo thread's work.
void BM_BesideBuildHandover(benchmark::State& state) {
  Scene scene;
  ToolSettings settings = inlineTools(ToolMode::Grasp);
  settings.buildBeside = true;
  ToolMachine tools(scene.bvh, settings);
  DeviceState s;
  s.pose.position = Eigen::Vector3d(0, 0, 46.0);
  int ticks = 0;
  for (auto _ : state) {
    s.buttons = 1;
    tools.update(s);
    while (tools.state() == ToolState::Building) {
      std::this_thread::sleep_for(std::chrono::microseconds(50));
      tools.update(s);
      ++ticks;
    }
    state.PauseTiming();
    s.buttons = 0;
    while (tools.state() != ToolState::Free) tools.update(s);
    state.ResumeTiming();
  }
  state.counters["polls"] = benchmark::Counter(ticks, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_BesideBuildHandover)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace palpa::haptics

BENCHMARK_MAIN();
