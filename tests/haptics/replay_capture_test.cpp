// Replay capture: a recorded session replayed through an inline loop gives back the recorded
// forces and the lattice as it was at the ticks asked for, with its grasp's model, each
// lattice handed over on its recorded tick.
#include "palpa/haptics/replay_capture.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <vector>

#include "palpa/core/procedural_shapes.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/scripted_device.h"

namespace palpa::haptics {
namespace {

struct SphereScene {
  core::TriangleMesh mesh = core::makeSphere(45.0, 24);
  core::MeshBvh bvh{mesh};
};

// Grasp the top of the sphere, pull 10 mm up, hold, let go and let it relax: 2.6 s at 1 kHz.
const char* kGraspPull = R"({"start": {"position_mm": [0, 0, 60]}, "steps": [
  {"grasp_at_mm": [0, 0, 46], "approach_s": 0.1},
  {"move_mm": [0, 0, 10], "over_s": 1.0},
  {"hold_s": 0.5},
  {"release": true},
  {"hold_s": 1.0}]})";

ToolSettings inlineTools() {
  ToolSettings t;
  t.buildBeside = false;
  return t;
}

// The session as the recorder would have it: every sample of an inline run of the script.
std::vector<ServoSample> recordSession(const core::MeshBvh& bvh,
                                       const ToolSettings& tools = inlineTools()) {
  ScriptedDevice device(parseKeyframeScript(kGraspPull, "grasp_pull.json"),
                        phantomPremium15_6Dof());
  ServoSettings settings;
  settings.ringCapacity = 4096;
  ServoLoop loop(device, bvh, tools, settings);
  std::vector<ServoSample> samples;
  ServoSample s;
  while (!device.finished()) {
    loop.tick();
    while (loop.samples().pop(&s, 1) == 1) samples.push_back(s);
  }
  return samples;
}

Eigen::Vector3d vec(const double* v) {
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

struct Recording {
  std::vector<ServoSample> samples;
  std::uint64_t graspStart = 0;  // the tick the grasp was handed over
  std::uint64_t lastHeld = 0;    // the last tick of the grasp, pulled and held
};

Recording makeRecording(const core::MeshBvh& bvh, const ToolSettings& tools = inlineTools()) {
  Recording r;
  r.samples = recordSession(bvh, tools);
  bool started = false;
  for (std::size_t k = 0; k < r.samples.size(); ++k) {
    if ((r.samples[k].toolEvents & kGraspStarted) != 0) {
      r.graspStart = k;
      started = true;
    }
    if (started && r.samples[k].tool == ToolState::Grasping) r.lastHeld = k;
  }
  return r;
}

TEST(ReplayCapture, GivesTheRecordedForcesAndTheLatticeAtTheTicksAskedFor) {
  SphereScene scene;
  const Recording rec = makeRecording(scene.bvh);
  ASSERT_GT(rec.samples.size(), 2500u);
  ASSERT_GT(rec.graspStart, 0u);
  ASSERT_GT(rec.lastHeld, rec.graspStart + 1000);  // pulled for 1 s and held
  const std::uint64_t last = rec.samples.size() - 1;

  const std::vector<std::uint64_t> ticks = {0, rec.graspStart, rec.lastHeld, last};
  // ToolSettings as a live session would have them: the capture builds inline regardless.
  const std::vector<CapturedFrame> frames = captureReplay(
      scene.bvh, ToolSettings{}, ServoSettings{}, rec.samples, phantomPremium15_6Dof(), ticks);
  ASSERT_EQ(frames.size(), ticks.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const CapturedFrame& f = frames[i];
    const ServoSample& recorded = rec.samples[ticks[i]];
    EXPECT_EQ(f.tick, ticks[i]);
    EXPECT_EQ(f.sample.tick, ticks[i]);
    // Bit for bit: the same build, the same inputs, the same arithmetic.
    EXPECT_EQ(vec(f.sample.simForce_mN), vec(recorded.simForce_mN)) << "tick " << ticks[i];
    EXPECT_EQ(vec(f.sample.force_mN), vec(recorded.force_mN)) << "tick " << ticks[i];
    EXPECT_EQ(f.sample.tool, recorded.tool) << "tick " << ticks[i];
    EXPECT_EQ(f.sample.graspId, recorded.graspId) << "tick " << ticks[i];
    EXPECT_EQ(f.lattice.positions.cols(), f.lattice.nodes);
  }
  EXPECT_GT(vec(rec.samples[rec.lastHeld].simForce_mN).norm(), 100.0);  // a real pull

  const CapturedFrame& before = frames[0];
  EXPECT_EQ(before.lattice.nodes, 0);
  EXPECT_EQ(before.lattice.graspId, 0u);
  EXPECT_EQ(before.model, nullptr);

  const CapturedFrame& start = frames[1];
  const CapturedFrame& held = frames[2];
  ASSERT_NE(held.model, nullptr);
  EXPECT_EQ(start.model, held.model);  // one grasp, one model
  const core::Lattice& lattice = held.model->lattice;
  ASSERT_GT(lattice.nodeCount(), 0);
  EXPECT_EQ(held.lattice.nodes, lattice.nodeCount());
  EXPECT_EQ(held.lattice.graspId, held.model->id);
  EXPECT_EQ(held.lattice.graspId, rec.samples[rec.lastHeld].graspId);
  EXPECT_EQ(held.lattice.tick, rec.lastHeld);
  EXPECT_FALSE(held.model->marked.empty());
  // The operation node is held at the finger, p0 + tip - tip0: it has moved with the tip since
  // the grasp began, by the pull.
  const int op = lattice.operationNode;
  ASSERT_GE(op, 0);
  const Eigen::Vector3d pulled = held.lattice.positions.col(op) - lattice.restPositions.col(op);
  EXPECT_GT(pulled.norm(), 1.0);
  const Eigen::Vector3d tipMoved =
      vec(rec.samples[rec.lastHeld].position_mm) - vec(rec.samples[rec.graspStart].position_mm);
  EXPECT_NEAR(tipMoved.z(), 10.0, 1e-6);
  const Eigen::Vector3d opMoved = held.lattice.positions.col(op) - start.lattice.positions.col(op);
  EXPECT_LT((opMoved - tipMoved).norm(), 1e-9);
}

TEST(ReplayCapture, HandsEachLatticeOverOnItsRecordedTick) {
  SphereScene scene;
  // As a live session: the grasp handed over 3 ticks after its press (made reproducible by
  // an inline run told to hand over there).
  const std::uint64_t press = makeRecording(scene.bvh).graspStart;
  ToolSettings late = inlineTools();
  late.handoverTicks = {press + 3};
  const Recording rec = makeRecording(scene.bvh, late);
  ASSERT_EQ(rec.graspStart, press + 3);
  ASSERT_EQ(rec.samples[press + 2].tool, ToolState::Building);

  const std::vector<std::uint64_t> ticks = {press + 2, press + 3, rec.lastHeld};
  const std::vector<CapturedFrame> frames = captureReplay(
      scene.bvh, ToolSettings{}, ServoSettings{}, rec.samples, phantomPremium15_6Dof(), ticks);
  ASSERT_EQ(frames.size(), 3u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const ServoSample& recorded = rec.samples[ticks[i]];
    EXPECT_EQ(frames[i].sample.tool, recorded.tool) << "tick " << ticks[i];
    EXPECT_EQ(frames[i].sample.graspId, recorded.graspId) << "tick " << ticks[i];
    EXPECT_EQ(vec(frames[i].sample.force_mN), vec(recorded.force_mN)) << "tick " << ticks[i];
    EXPECT_EQ(vec(frames[i].sample.torque_mNmm), vec(recorded.torque_mNmm)) << "tick " << ticks[i];
  }
  EXPECT_EQ(frames[0].lattice.nodes, 0);  // still being built
  EXPECT_EQ(frames[0].model, nullptr);
  EXPECT_GT(frames[1].lattice.nodes, 0);
  ASSERT_NE(frames[1].model, nullptr);
  EXPECT_EQ(frames[1].model->id, rec.samples[press + 3].graspId);
  EXPECT_GT(vec(rec.samples[rec.lastHeld].force_mN).norm(), 100.0);
}

// A recording without its grip (made before the jaws) reviews as it ran: the jaws of its
// time held through a pull that tears under today's. With its grip the review's frame on the
// tear's tick shows the tear, and the lattice let go on the next.
TEST(ReplayCapture, ARecordingWithoutItsGripReviewsWithTheJawsOfItsTime) {
  SphereScene scene;
  ToolSettings tools = inlineTools();
  core::applyModel(core::GraspModel::Tissue, core::kTissuePoissonRatio, tools.grasp);
  tools.grasp.support = {true, -40.0};
  tools.grasp.jaws.tearStrain = 0.05;  // reached within a few mm of the 10 mm pull
  const Recording rec = makeRecording(scene.bvh, tools);
  std::uint64_t torn = 0, released = 0;
  for (std::size_t k = rec.graspStart; k < rec.samples.size(); ++k) {
    if (torn == 0 && (rec.samples[k].toolEvents & kTorn) != 0) torn = k;
    if (released == 0 && (rec.samples[k].buttons & 1u) == 0) released = k;
  }
  ASSERT_GT(torn, rec.graspStart);
  ASSERT_GT(released, torn + 100);  // the button held on after the tear
  EXPECT_NEAR(rec.samples[torn - 1].grip_mN, 6800.0, 1e-9);

  const std::vector<std::uint64_t> ticks{torn, torn + 1, released - 1};
  const std::vector<CapturedFrame> withGrip =
      captureReplay(scene.bvh, tools, ServoSettings{}, rec.samples, phantomPremium15_6Dof(), ticks);
  ASSERT_EQ(withGrip.size(), 3u);
  EXPECT_EQ(withGrip[0].sample.toolEvents & kTorn, kTorn);
  EXPECT_EQ(withGrip[1].sample.tool, ToolState::Relaxing);

  std::vector<ServoSample> old = rec.samples;
  for (ServoSample& s : old) s.grip_mN = std::numeric_limits<double>::quiet_NaN();
  const std::vector<CapturedFrame> frames =
      captureReplay(scene.bvh, tools, ServoSettings{}, old, phantomPremium15_6Dof(), ticks);
  ASSERT_EQ(frames.size(), 3u);
  for (const CapturedFrame& f : frames) {
    EXPECT_EQ(f.sample.toolEvents & (kSlipped | kCrushed | kTorn), 0u) << "tick " << f.tick;
    EXPECT_EQ(f.sample.tool, ToolState::Grasping) << "tick " << f.tick;
    EXPECT_EQ(f.sample.grip_mN, std::numeric_limits<double>::infinity()) << "tick " << f.tick;
    EXPECT_EQ(f.lattice.graspId, rec.samples[rec.graspStart].graspId) << "tick " << f.tick;
    EXPECT_GT(f.sample.maxStrain, 0.05) << "tick " << f.tick;  // past today's tear, held
  }
}

TEST(ReplayCapture, NoTicksGiveNoFrames) {
  SphereScene scene;
  const Recording rec = makeRecording(scene.bvh);
  const std::vector<CapturedFrame> frames = captureReplay(
      scene.bvh, ToolSettings{}, ServoSettings{}, rec.samples, phantomPremium15_6Dof(), {});
  EXPECT_TRUE(frames.empty());
}

TEST(ReplayCapture, IgnoresTicksPastTheEndAndKeepsARepeatedOneOnce) {
  SphereScene scene;
  const Recording rec = makeRecording(scene.bvh);
  const std::uint64_t n = rec.samples.size();
  const std::vector<std::uint64_t> ticks = {rec.lastHeld, 5, rec.lastHeld, n, n + 1000};
  const std::vector<CapturedFrame> frames = captureReplay(
      scene.bvh, ToolSettings{}, ServoSettings{}, rec.samples, phantomPremium15_6Dof(), ticks);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].tick, 5u);
  EXPECT_EQ(frames[1].tick, rec.lastHeld);
  EXPECT_EQ(vec(frames[1].sample.simForce_mN), vec(rec.samples[rec.lastHeld].simForce_mN));
  EXPECT_NE(frames[1].model, nullptr);
}

}  // namespace
}  // namespace palpa::haptics
