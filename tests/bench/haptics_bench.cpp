// The servo tick's own cost in each tool state, on the paper's sphere (45 mm, 3456 triangles),
// and how long a lattice built beside the loop takes to be handed over. The loop's period
// under load is `palpa servo-check --render`.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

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

// The tissue model on the sphere, as `palpa simulate --organ sphere` grasps it: the 5 mm jaw
// bonded to a graded lattice that covers the organ, glued below z = -40.
ToolSettings tissueTools() {
  ToolSettings t = inlineTools(ToolMode::Grasp);
  core::applyModel(core::GraspModel::Tissue, core::kTissuePoissonRatio, t.grasp);
  t.grasp.support = {true, -40.0};
  return t;
}

// The ticks' own work (busy_us of the left hand's samples: the whole tick) as percentiles.
void tickPercentiles(benchmark::State& state, std::vector<float>& busy_us,
                     std::vector<float>& iterations) {
  if (busy_us.empty()) return;
  std::sort(iterations.begin(), iterations.end());
  state.counters["cg_p50"] = iterations[iterations.size() / 2];
  state.counters["cg_p99"] = iterations[static_cast<std::size_t>(0.99 * (iterations.size() - 1))];
  std::sort(busy_us.begin(), busy_us.end());
  auto at = [&](double q) {
    return static_cast<double>(busy_us[static_cast<std::size_t>(q * (busy_us.size() - 1))]);
  };
  state.counters["p50_us"] = at(0.5);
  state.counters["p99_us"] = at(0.99);
  state.counters["max_us"] = static_cast<double>(busy_us.back());
}

// The size of the left hand's lattice: its nodes, springs and cells with a volume term.
void latticeCounters(benchmark::State& state, const ServoLoop& loop) {
  const core::Grasp* grasp = loop.tools(0).grasp();
  if (grasp == nullptr) return;
  state.counters["nodes"] = grasp->lattice().nodeCount();
  state.counters["springs"] = static_cast<double>(grasp->lattice().springs.size());
  state.counters["cells"] = grasp->lattice().cellCount();
}

// Runs the ticks, keeping each tick's busy_us from the left hand's samples (the first of each
// tick's samples; the right's carries the same).
void timeTicks(benchmark::State& state, ServoLoop& loop) {
  std::vector<float> busy, iterations;
  busy.reserve(1 << 20);
  iterations.reserve(1 << 20);
  ServoSample sink[512];
  auto drain = [&] {
    const std::size_t n = loop.samples().pop(sink, 512);
    for (std::size_t k = 0; k < n; ++k) {
      if (sink[k].hand != 0 || busy.size() == busy.capacity()) continue;
      busy.push_back(sink[k].busy_us);
      iterations.push_back(static_cast<float>(sink[k].cgIterations));
    }
  };
  drain();
  std::size_t n = 0;
  for (auto _ : state) {
    loop.tick();
    if (++n % 128 == 0) drain();
  }
  drain();
  tickPercentiles(state, busy, iterations);
}

// One hand holding a tissue-model grasp pulled 5 mm: the reference for the two hands below.
void BM_TickGraspingTissueModel(benchmark::State& state) {
  Scene scene;
  FixedDevice device;
  device.state.pose.position = Eigen::Vector3d(-15.0, 0.0, 43.0);
  device.state.buttons = 1;
  ServoLoop loop(device, scene.bvh, tissueTools());
  loop.tick();
  device.state.pose.position.z() += 5.0;
  for (int k = 0; k < 200; ++k) loop.tick();
  timeTicks(state, loop);
  state.counters["grasping"] = loop.tools().state() == ToolState::Grasping;
  latticeCounters(state, loop);
}
BENCHMARK(BM_TickGraspingTissueModel);

// Two hands on one shared lattice: the left grasps at x = -15 mm and lifts 5 mm, the right's
// jaws join its lattice at x = +15 mm and pull 5 mm up and out; both bonds in one solve.
void BM_TickTwoHandsSharedLattice(benchmark::State& state) {
  Scene scene;
  FixedDevice left, right;
  left.state.pose.position = Eigen::Vector3d(-15.0, 0.0, 43.0);
  left.state.buttons = 1;
  right.state.pose.position = Eigen::Vector3d(15.0, 0.0, 43.0);
  const ToolSettings tools = tissueTools();
  ServoLoop loop(left, right, scene.bvh, tools, tools);
  loop.tick();  // the left grasps (an inline build)
  right.state.buttons = 1;
  loop.tick();  // the right joins
  left.state.pose.position.z() += 5.0;
  right.state.pose.position += Eigen::Vector3d(3.5, 0.0, 3.5);
  for (int k = 0; k < 200; ++k) loop.tick();
  timeTicks(state, loop);
  state.counters["shared"] = loop.tools(0).state() == ToolState::Grasping &&
                             loop.tools(1).state() == ToolState::Free &&
                             loop.tools(0).grasp()->secondGrip() != nullptr;
  latticeCounters(state, loop);
}
BENCHMARK(BM_TickTwoHandsSharedLattice);

// The tissue model's probe (the catalog's sphere: jaw bond, graded lattice glued below
// z = -40), pressed 4 mm in and held, or sweeping 60 mm of arc across the top and back at
// 30 mm/s, sliding in the friction cone (closest point, normal and the footprint embedded
// afresh on the ticks it slides, and the lattices that follow it handed over).
void BM_TickProbingTissue(benchmark::State& state) {
  const bool sweep = state.range(0) != 0;
  Scene scene;
  FixedDevice device;
  ToolSettings settings = inlineTools(ToolMode::Probe);
  core::applyModel(core::GraspModel::Tissue, core::kTissuePoissonRatio, settings.grasp);
  settings.grasp.support = {true, -40.0};
  // The sliding probe's lattice is built again further along as it goes: beside the loop, as
  // live, so that the ticks are the servo thread's own work.
  settings.buildBeside = true;
  auto onArc = [](double s, double r) {
    return Eigen::Vector3d(r * std::sin(s / 45.0), 0.0, r * std::cos(s / 45.0));
  };
  ServoLoop loop(device, scene.bvh, settings);
  for (int k = 0; k <= 200; ++k) {
    device.state.pose.position = onArc(-30.0, 46.0 - 5.0 * k / 200.0);
    loop.tick();
  }
  for (int k = 0; k < 200 || loop.tools().grasp() == nullptr; ++k) {
    if (k >= 200) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    loop.tick();
  }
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
