// The servo loop: a tick allocates nothing, every tick leaves one sample, a full ring is
// counted and never blocks, the lattice reaches the render side, bad device readings give
// zero force, and a device with its own scheduler drives the ticks.
#include "palpa/haptics/servo_loop.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "alloc_counter.h"
#include "manual_device.h"
#include "palpa/core/geometry_kernels.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/replay_device.h"
#include "palpa/haptics/scripted_device.h"

namespace palpa::haptics {
namespace {

struct SphereScene {
  core::TriangleMesh mesh = core::makeSphere(45.0, 24);
  core::MeshBvh bvh{mesh};
};

// Grasp the top of the sphere, pull 10 mm, twist 45 degrees, hold: 11.1 s at 1 kHz.
const char* kPullTwist = R"({"start": {"position_mm": [0, 0, 60]}, "steps": [
  {"grasp_at_mm": [0, 0, 46], "approach_s": 0.1},
  {"move_mm": [0, 0, 10], "over_s": 3.0},
  {"twist_deg": 45, "axis": [0, 0, 1], "over_s": 3.0},
  {"hold_s": 5.0},
  {"release": true}]})";

ToolSettings tools(bool beside) {
  ToolSettings t;
  t.buildBeside = beside;
  return t;
}

TEST(ServoLoop, TheAllocationCountSeesEigensHeap) {
  // Eigen allocates through malloc, not operator new: the counter must see it, or the
  // allocation tests below would be blind to an Eigen temporary in the tick.
  SphereScene scene;
  const std::size_t before = palpa::test::allocationCount();
  const Eigen::Matrix3Xd normals = core::angleWeightedNormals(scene.mesh);  // in palpa_core
  EXPECT_GE(palpa::test::allocationCount() - before, 1u);
  EXPECT_EQ(normals.cols(), scene.mesh.vertexCount());
}

TEST(ServoLoop, TenThousandTicksAllocateNothing) {
  SphereScene scene;
  ScriptedDevice device(parseKeyframeScript(kPullTwist, "pull_twist.json"),
                        phantomPremium15_6Dof());
  ServoLoop loop(device, scene.bvh, tools(false));
  // Up to the grasp: the inline build allocates, as set-up may.
  while (loop.tools().state() != ToolState::Grasping) {
    loop.tick();
    ASSERT_LT(loop.tickCount(), 1000u);
  }
  const std::size_t before = palpa::test::allocationCount();
  for (int k = 0; k < 10000; ++k) loop.tick();
  EXPECT_EQ(palpa::test::allocationCount() - before, 0u);
  // It was working all along: pulled and twisted, the lattice pulls back and resists.
  EXPECT_EQ(loop.tools().state(), ToolState::Grasping);
  EXPECT_LT(device.lastWrench().force.z(), -100.0);
  EXPECT_GT(std::abs(device.lastWrench().torque.z()), 1.0);
}

TEST(ServoLoop, GraspStartBesideTheLoopAllocatesNothingOnTheServoThread) {
  SphereScene scene;
  ScriptedDevice device(parseKeyframeScript(kPullTwist, "pull_twist.json"),
                        phantomPremium15_6Dof());
  ServoLoop loop(device, scene.bvh, tools(true));
  const std::size_t before = palpa::test::allocationCountOnThisThread();
  int buildingTicks = 0;
  for (int k = 0; k < 3000; ++k) {
    loop.tick();
    buildingTicks += loop.tools().state() == ToolState::Building;
    // Give the builder thread its time, as real 1 ms periods would.
    if (loop.tools().state() == ToolState::Building) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  EXPECT_EQ(palpa::test::allocationCountOnThisThread() - before, 0u);
  EXPECT_EQ(loop.tools().state(), ToolState::Grasping);
  EXPECT_GE(buildingTicks, 1);
}

TEST(ServoLoop, JawsThatSlideAndCrushAllocateNothingAndFillTheirSamples) {
  // The tissue model's jaws on the sphere: held at 10 mN they slide along x, then the grip is
  // raised to 20 N, past the crush pressure (210 kPa over the 78.5 mm^2 jaw face: 16.5 N).
  SphereScene scene;
  ScriptedDevice device(parseKeyframeScript(R"({"start": {"position_mm": [0, 0, 60]}, "steps": [
      {"grasp_at_mm": [0, 0, 45], "approach_s": 0.1, "grip_N": 0.01},
      {"move_mm": [3, 0, 0], "over_s": 2.0},
      {"grip_N": 20, "over_s": 1.0},
      {"hold_s": 0.5}]})",
                                            "slide_crush.json"),
                        phantomPremium15_6Dof());
  ToolSettings jaws = tools(false);
  core::applyModel(core::GraspModel::Tissue, core::kTissuePoissonRatio, jaws.grasp);
  jaws.grasp.support = {true, -40.0};
  ServoSettings settings;
  settings.ringCapacity = 8192;
  ServoLoop loop(device, scene.bvh, jaws, settings);
  while (loop.tools().state() != ToolState::Grasping) {
    loop.tick();
    ASSERT_LT(loop.tickCount(), 1000u);
  }
  const std::size_t before = palpa::test::allocationCount();
  while (!device.finished()) loop.tick();
  EXPECT_EQ(palpa::test::allocationCount() - before, 0u);
  EXPECT_EQ(loop.tools().state(), ToolState::Grasping);
  EXPECT_LT(loop.tools().grasp()->slip().x(), -0.2);  // the jaws slid back over the tissue

  std::vector<ServoSample> samples(8192);
  const std::size_t n = loop.samples().pop(samples.data(), samples.size());
  int crushes = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const ServoSample& s = samples[k];
    if ((s.toolEvents & kCrushed) != 0) {
      ++crushes;
      EXPECT_GT(s.damage, 1.0);
      EXPECT_LT(s.damage, 1.01);
      const double r = loop.tools().settings().grasp.jawRadius_mm;
      EXPECT_NEAR(s.grip_mN / (M_PI * r * r), 210.0 * s.damage, 1e-9);
    } else {
      EXPECT_EQ(s.damage, 0.0);
    }
    if (s.tool != ToolState::Grasping) continue;
    // The contact is the jaws' centre: behind the tip along x by the slide so far.
    EXPECT_LE(s.contact_mm[0], s.position_mm[0] + 1e-9) << k;
  }
  EXPECT_EQ(crushes, 1);
  // Half way through the slide the jaws hold at 10 mN, closed; at the end at 20 N.
  EXPECT_NEAR(samples[1100].grip_mN, 10.0, 1e-9);
  // At the end the contact lags the tip by the whole slide (x: the grasp point was on the axis).
  EXPECT_NEAR(samples[n - 1].contact_mm[0] - samples[n - 1].position_mm[0],
              loop.tools().grasp()->slip().x(), 0.05);
  EXPECT_NEAR(samples[n - 1].grip_mN, 20000.0, 1e-6);
}

TEST(ServoLoop, EveryTickLeavesOneSampleInOrder) {
  SphereScene scene;
  ScriptedDevice device(parseKeyframeScript(kPullTwist, "pull_twist.json"),
                        phantomPremium15_6Dof());
  ServoSettings settings;
  settings.ringCapacity = 4096;
  ServoLoop loop(device, scene.bvh, tools(false), settings);
  for (int k = 0; k < 3000; ++k) loop.tick();
  std::vector<ServoSample> samples(4096);
  const std::size_t n = loop.samples().pop(samples.data(), samples.size());
  ASSERT_EQ(n, 3000u);
  int grasped = 0;
  std::uint64_t iterationsHeld = 0;
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_EQ(samples[k].tick, k);
    EXPECT_NEAR(samples[k].time_s, 1e-3 * static_cast<double>(k), 1e-12);
    grasped += (samples[k].toolEvents & kGraspStarted) != 0;
    // The solver's iterations are the grasp's: none before it, some while it pulls.
    if (samples[k].tool == ToolState::Free) {
      EXPECT_EQ(samples[k].cgIterations, 0u) << k;
    }
    if (samples[k].tool == ToolState::Grasping) iterationsHeld += samples[k].cgIterations;
  }
  EXPECT_EQ(grasped, 1);
  EXPECT_GT(iterationsHeld, 1000u);
  ASSERT_NE(loop.tools().grasp(), nullptr);
  EXPECT_EQ(samples[n - 1].cgIterations,
            static_cast<std::uint32_t>(loop.tools().grasp()->lastStep().iterations));
  EXPECT_EQ(samples[100].buttons, 0u);
  EXPECT_EQ(samples[2000].buttons, 1u);
  EXPECT_EQ(samples[2000].tool, ToolState::Grasping);
  EXPECT_EQ(loop.stats().ringOverflows, 0u);
}

TEST(ServoLoop, AFullRingIsCountedAndNeverBlocks) {
  SphereScene scene;
  ScriptedDevice device(parseKeyframeScript(kPullTwist, "pull_twist.json"),
                        phantomPremium15_6Dof());
  ServoSettings settings;
  settings.ringCapacity = 64;
  ServoLoop loop(device, scene.bvh, tools(false), settings);
  for (int k = 0; k < 1000; ++k) loop.tick();  // nobody drains
  const ServoStats stats = loop.stats();
  EXPECT_EQ(stats.ticks, 1000u);
  EXPECT_EQ(stats.ringOverflows, 1000u - 64u);
  std::vector<ServoSample> samples(64);
  ASSERT_EQ(loop.samples().pop(samples.data(), 64), 64u);
  EXPECT_EQ(samples.back().tick, 63u);  // the oldest are kept, the newest were dropped
}

TEST(ServoLoop, PublishesTheLatticeToTheRenderSide) {
  SphereScene scene;
  ScriptedDevice device(parseKeyframeScript(kPullTwist, "pull_twist.json"),
                        phantomPremium15_6Dof());
  ServoLoop loop(device, scene.bvh, tools(false));
  for (int k = 0; k < 50; ++k) loop.tick();
  EXPECT_FALSE(loop.lattice().take());  // nothing grasped, nothing published
  for (int k = 0; k < 1500; ++k) loop.tick();
  ASSERT_TRUE(loop.lattice().take());
  const core::LatticeSnapshot& s = loop.lattice().front();
  const core::Grasp* grasp = loop.tools().grasp();
  ASSERT_NE(grasp, nullptr);
  EXPECT_EQ(s.graspId, loop.tools().graspId());
  EXPECT_EQ(s.tick, 1549u);
  ASSERT_EQ(s.nodes, grasp->lattice().nodeCount());
  EXPECT_EQ(s.positions.leftCols(s.nodes), grasp->solver().positions());
  const std::shared_ptr<const GraspModel> model = loop.latestModel();
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->id, s.graspId);
  EXPECT_EQ(model->lattice.nodeCount(), s.nodes);
  EXPECT_FALSE(model->marked.empty());
}

TEST(ServoLoop, BadReadingsRenderZeroAndTheGraspGoesOn) {
  SphereScene scene;
  test::ManualDevice device(phantomPremium15_6Dof());
  ServoLoop loop(device, scene.bvh, tools(false));
  device.at(Eigen::Vector3d(0, 0, 46), true);
  for (int k = 0; k < 100; ++k) loop.tick();
  for (int k = 1; k <= 200; ++k) {
    device.at(Eigen::Vector3d(0, 0, 46 + 0.02 * k), true);
    loop.tick();
  }
  ASSERT_EQ(loop.tools().state(), ToolState::Grasping);
  EXPECT_LT(device.sent.force.z(), -50.0);
  device.at(Eigen::Vector3d(0, std::nan(""), 50), true);
  loop.tick();
  EXPECT_EQ(device.sent.force.norm(), 0.0);
  device.readable = false;
  loop.tick();
  EXPECT_EQ(loop.stats().unreadTicks, 1u);
  device.readable = true;
  device.at(Eigen::Vector3d(0, 0, 50), true);
  for (int k = 0; k < 100; ++k) loop.tick();
  EXPECT_EQ(loop.tools().state(), ToolState::Grasping);
  EXPECT_LT(device.sent.force.z(), -50.0);
  std::vector<ServoSample> samples(512);
  const std::size_t n = loop.samples().pop(samples.data(), samples.size());
  ASSERT_EQ(n, 402u);
  EXPECT_NE(samples[300].safetyEvents & kBadPose, 0u);
  EXPECT_NE(samples[301].toolEvents & kDeviceUnread, 0u);
  // The bad pose's tick did not step the lattice: it has no solver iterations of its own.
  EXPECT_GT(samples[299].cgIterations, 0u);
  EXPECT_EQ(samples[300].cgIterations, 0u);
}

TEST(ServoLoop, GraspStartRampsTheForceIn) {
  SphereScene scene;
  test::ManualDevice device(phantomPremium15_6Dof());
  ServoLoop loop(device, scene.bvh, tools(false));
  // Grasp 1 mm below the surface: the tissue pushes from the first tick.
  device.at(Eigen::Vector3d(0, 0, 46), false);
  loop.tick();
  device.at(Eigen::Vector3d(0, 0, 46), true);
  loop.tick();
  for (int k = 1; k <= 100; ++k) {
    device.at(Eigen::Vector3d(0, 0, 46 + 0.05 * k), true);
    loop.tick();
  }
  std::vector<ServoSample> samples(256);
  const std::size_t n = loop.samples().pop(samples.data(), samples.size());
  ASSERT_EQ(n, 102u);
  // The grasp starts in sample 1; in sample 11, the ramp's 11th of 50 ticks, the rendered force
  // is at most 11/50 of the simulated one.
  const ServoSample& s = samples[11];
  const double rendered = Eigen::Vector3d(s.force_mN[0], s.force_mN[1], s.force_mN[2]).norm();
  const double simulated =
      Eigen::Vector3d(s.simForce_mN[0], s.simForce_mN[1], s.simForce_mN[2]).norm();
  EXPECT_GT(simulated, 1.0);
  EXPECT_LE(rendered, 0.22 * simulated + 1e-9);
  EXPECT_GE(rendered, 0.2 * simulated);
}

TEST(ServoLoop, TheGraspStepsByTheLoopsPeriod) {
  // A 500 Hz loop with the tools' solver left at its 1 ms default: each tick is 2 ms of real
  // time, so each lattice step must be 2 ms of simulated time too, or the tissue would move
  // at half speed.
  SphereScene scene;
  ServoSettings settings;
  settings.period_s = 2e-3;
  ToolSettings t = tools(false);
  ASSERT_EQ(t.grasp.solver.timeStep_s, 1e-3);
  test::ManualDevice device(phantomPremium15_6Dof());
  ServoLoop loop(device, scene.bvh, t, settings);
  device.at(Eigen::Vector3d(0, 0, 46), false);
  loop.tick();
  device.at(Eigen::Vector3d(0, 0, 46), true);
  loop.tick();
  ASSERT_EQ(loop.tools().state(), ToolState::Grasping);
  ASSERT_NE(loop.tools().grasp(), nullptr);
  EXPECT_EQ(loop.tools().grasp()->solver().settings().timeStep_s, 2e-3);
  EXPECT_EQ(loop.tools().grasp()->settings().solver.timeStep_s, 2e-3);
}

std::vector<ServoSample> record(Device& device, const core::MeshBvh& bvh, int ticks,
                                ServoSettings settings = {}) {
  settings.ringCapacity = static_cast<std::size_t>(ticks);
  ServoLoop loop(device, bvh, tools(false), settings);
  for (int k = 0; k < ticks; ++k) loop.tick();
  std::vector<ServoSample> samples(static_cast<std::size_t>(ticks));
  samples.resize(loop.samples().pop(samples.data(), samples.size()));
  return samples;
}

Eigen::Vector3d vec(const double* v) {
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

TEST(ServoLoop, ReplayReproducesTheRecordedForcesExactly) {
  SphereScene scene;
  ScriptedDevice scripted(parseKeyframeScript(kPullTwist, "pull_twist.json"),
                          phantomPremium15_6Dof());
  const std::vector<ServoSample> recorded = record(scripted, scene.bvh, 8000);
  ASSERT_EQ(recorded.size(), 8000u);
  ReplayDevice replay(recorded, phantomPremium15_6Dof());
  const std::vector<ServoSample> replayed = record(replay, scene.bvh, 8000);
  ASSERT_EQ(replayed.size(), 8000u);
  EXPECT_TRUE(replay.finished());
  double peak = 0.0;
  for (std::size_t k = 0; k < recorded.size(); ++k) {
    ASSERT_EQ(vec(replayed[k].force_mN), vec(recorded[k].force_mN)) << "tick " << k;
    ASSERT_EQ(vec(replayed[k].torque_mNmm), vec(recorded[k].torque_mNmm)) << "tick " << k;
    ASSERT_EQ(replayed[k].tool, recorded[k].tool) << "tick " << k;
    peak = std::max(peak, vec(recorded[k].force_mN).norm());
  }
  EXPECT_GT(peak, 500.0);  // a real pull, not zeros compared with zeros
}

// Three grasps near the top, pulled, one twisted, each let go to relax: 3.7 s at 1 kHz.
const char* kThreeGrasps = R"({"start": {"position_mm": [0, 0, 60]}, "steps": [
  {"grasp_at_mm": [0, 0, 46], "approach_s": 0.2}, {"move_mm": [0, 0, 5], "over_s": 0.5},
  {"hold_s": 0.2}, {"release": true}, {"hold_s": 0.3},
  {"grasp_at_mm": [5, 0, 46], "approach_s": 0.2}, {"move_mm": [3, 0, 3], "over_s": 0.5},
  {"twist_deg": 20, "axis": [0, 0, 1], "over_s": 0.3}, {"release": true}, {"hold_s": 0.3},
  {"grasp_at_mm": [0, 5, 46], "approach_s": 0.2}, {"move_mm": [0, 0, 6], "over_s": 0.6},
  {"release": true}, {"hold_s": 0.4}]})";

TEST(ServoLoop, AReplayOfLateHandoversReproducesTheRecordedForcesExactly) {
  SphereScene scene;
  ScriptedDevice scripted(parseKeyframeScript(kThreeGrasps, "three_grasps.json"),
                          phantomPremium15_6Dof());
  ServoSettings settings;
  settings.ringCapacity = 8192;
  // As a live session: built beside the loop, each lattice handed over some ticks after its
  // press, however long the builder thread takes.
  std::vector<ServoSample> live(8192);
  {
    ServoLoop loop(scripted, scene.bvh, tools(true), settings);
    while (!scripted.finished()) {
      loop.tick();
      if (loop.tools().state() == ToolState::Building) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
    live.resize(loop.samples().pop(live.data(), live.size()));
  }
  ASSERT_GT(live.size(), 3600u);
  // Three grasps, each met later than the tick its button closed.
  std::vector<std::size_t> presses, starts;
  for (std::size_t k = 1; k < live.size(); ++k) {
    if (live[k].buttons == 1u && live[k - 1].buttons == 0u) presses.push_back(k);
    if ((live[k].toolEvents & kGraspStarted) != 0) starts.push_back(k);
  }
  ASSERT_EQ(presses.size(), 3u);
  ASSERT_EQ(starts.size(), 3u);
  for (std::size_t g = 0; g < 3; ++g) EXPECT_GT(starts[g], presses[g]) << "grasp " << g;

  ToolSettings replayTools = tools(false);
  replayTools.handoverTicks = handoverTicks(live);
  EXPECT_EQ(replayTools.handoverTicks.size(), 3u);
  ReplayDevice replay(live, phantomPremium15_6Dof());
  ServoLoop loop(replay, scene.bvh, replayTools, settings);
  std::vector<ServoSample> replayed(live.size());
  for (std::size_t k = 0; k < live.size(); ++k) loop.tick();
  ASSERT_EQ(loop.samples().pop(replayed.data(), replayed.size()), live.size());
  double peak = 0.0, peakTorque = 0.0;
  for (std::size_t k = 0; k < live.size(); ++k) {
    ASSERT_EQ(vec(replayed[k].force_mN), vec(live[k].force_mN)) << "tick " << k;
    ASSERT_EQ(vec(replayed[k].torque_mNmm), vec(live[k].torque_mNmm)) << "tick " << k;
    ASSERT_EQ(replayed[k].tool, live[k].tool) << "tick " << k;
    ASSERT_EQ(replayed[k].toolEvents, live[k].toolEvents) << "tick " << k;
    ASSERT_EQ(replayed[k].graspId, live[k].graspId) << "tick " << k;
    peak = std::max(peak, vec(live[k].force_mN).norm());
    peakTorque = std::max(peakTorque, vec(live[k].torque_mNmm).norm());
  }
  EXPECT_GT(peak, 300.0);  // real pulls, not zeros compared with zeros
  EXPECT_GT(peakTorque, 1.0);
}

TEST(ServoLoop, TorqueIsRenderedOnlyWhereTheDeviceCan) {
  SphereScene scene;
  ServoSettings settings;
  settings.deviceOrigin_mm = Eigen::Vector3d(0, 0, 40);  // the Touch's 70 mm height around the top
  ScriptedDevice touch(parseKeyframeScript(kPullTwist, "pull_twist.json"), touchDevice());
  ScriptedDevice premium(parseKeyframeScript(kPullTwist, "pull_twist.json"),
                         phantomPremium15_6Dof());
  const ServoSample t = record(touch, scene.bvh, 6000, settings).back();
  const ServoSample p = record(premium, scene.bvh, 6000, settings).back();
  // Twisted 45 degrees: the lattice resists about -z on both.
  EXPECT_LT(t.simTorque_mNmm[2], -10.0);
  EXPECT_EQ(vec(t.torque_mNmm).norm(), 0.0);  // the Touch has no torque motors
  EXPECT_EQ(vec(p.torque_mNmm), vec(p.simTorque_mNmm));
  EXPECT_EQ(t.safetyEvents & kOutOfWorkspace, 0u);
  EXPECT_LT(t.force_mN[2], -100.0);
}

// A device with a scheduler of its own, which calls the tick from its thread.
class ClockedDevice final : public Device {
 public:
  const DeviceInfo& info() const noexcept override { return m_info; }
  bool read(DeviceState& out) noexcept override {
    out.pose.position = Eigen::Vector3d(0, 0, 80);
    return true;
  }
  void setWrench(const core::Wrench&) noexcept override {}
  bool startServo(ServoTick tick, void* context) override {
    m_thread = std::thread([tick, context] {
      for (int k = 0; k < 250; ++k) tick(context);
    });
    return true;
  }
  void stopServo() noexcept override {
    if (m_thread.joinable()) m_thread.join();
  }

 private:
  DeviceInfo m_info = phantomPremium15_6Dof();
  std::thread m_thread;
};

TEST(ServoLoop, ADeviceWithItsOwnSchedulerDrivesTheTicks) {
  SphereScene scene;
  ClockedDevice device;
  ServoLoop loop(device, scene.bvh, tools(true));
  loop.start();
  loop.stop();
  const ServoStats stats = loop.stats();
  EXPECT_TRUE(stats.deviceClock);
  EXPECT_EQ(stats.ticks, 250u);
  EXPECT_EQ(stats.period.count, 249u);
}

// Sleeps 3.5 ms in its 50th read: the loop passes two deadlines.
class StallingDevice final : public Device {
 public:
  const DeviceInfo& info() const noexcept override { return m_info; }
  bool read(DeviceState& out) noexcept override {
    if (++m_reads == 50) std::this_thread::sleep_for(std::chrono::microseconds(3500));
    out.pose.position = Eigen::Vector3d(0, 0, 80);
    return true;
  }
  void setWrench(const core::Wrench&) noexcept override {}
  int reads() const { return m_reads.load(); }

 private:
  DeviceInfo m_info = phantomPremium15_6Dof();
  std::atomic<int> m_reads{0};
};

TEST(ServoLoop, ALateTickCountsTheDeadlinesItPassed) {
  SphereScene scene;
  StallingDevice device;
  ServoLoop loop(device, scene.bvh, tools(true));
  loop.start();
  for (int k = 0; k < 2000 && device.reads() < 100; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  loop.stop();
  const ServoStats stats = loop.stats();
  EXPECT_GE(stats.missedTicks, 2u);
  EXPECT_GE(stats.period.max_us, 3500.0);
}

TEST(ServoLoop, OwnThreadTicksUntilStopped) {
  SphereScene scene;
  ScriptedDevice device(parseKeyframeScript(kPullTwist, "pull_twist.json"),
                        phantomPremium15_6Dof());
  ServoLoop loop(device, scene.bvh, tools(true));
  loop.start();
  for (int k = 0; k < 2000 && loop.tickCount() < 200; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  loop.stop();
  const ServoStats stats = loop.stats();
  EXPECT_FALSE(stats.deviceClock);
  EXPECT_GE(stats.ticks, 200u);
  EXPECT_EQ(stats.period.count, stats.ticks - 1);
  // Every period is at least the 1 ms it sleeps to, less the clock's own jitter.
  EXPECT_GE(stats.period.p50_us, 900.0);
  std::vector<ServoSample> samples(stats.ticks);
  EXPECT_EQ(loop.samples().pop(samples.data(), samples.size()), stats.ticks);
}

}  // namespace
}  // namespace palpa::haptics
