// The mouse device: the tip follows the UI's target at the speed limits and lands on it, the
// button is bit 0, bad input is ignored, reads allocate nothing, a concurrent reader never sees
// a torn target, and a servo loop grasps with it without allocating. Also the loop's newest
// sample for a HUD.
#include "palpa/haptics/mouse_device.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include "alloc_counter.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/haptics/servo_loop.h"

namespace palpa::haptics {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct SphereScene {
  core::TriangleMesh mesh = core::makeSphere(45.0, 24);
  core::MeshBvh bvh{mesh};
};

ToolSettings inlineTools() {
  ToolSettings t;
  t.buildBeside = false;
  return t;
}

TEST(MouseDevice, ReachesTheTargetAtTheSpeedLimit) {
  const Eigen::Vector3d start(1.0, 2.0, 3.0);
  MouseDevice device(start);
  device.moveBy(Eigen::Vector3d(10.0, 0.0, 0.0));
  const Eigen::Vector3d target = device.target().position;
  EXPECT_EQ(target, Eigen::Vector3d(11.0, 2.0, 3.0));
  // 200 mm/s at 1 kHz: 0.2 mm a read, so 10 mm takes ceil(10 / 0.2) = 50 reads.
  const int expected = static_cast<int>(std::ceil(10.0 / (MouseDevice::kMaxSpeed_mmps * 1e-3)));
  ASSERT_EQ(expected, 50);
  DeviceState state;
  Eigen::Vector3d last = start;
  double longest = 0.0;
  int reads = 0;
  while (state.pose.position != target && reads < 1000) {
    ASSERT_TRUE(device.read(state));
    ++reads;
    longest = std::max(longest, (state.pose.position - last).norm());
    // A straight line: only x moves.
    EXPECT_EQ(state.pose.position.y(), 2.0);
    EXPECT_EQ(state.pose.position.z(), 3.0);
    last = state.pose.position;
  }
  EXPECT_EQ(reads, expected);
  EXPECT_LE(longest, 0.2 + 1e-12);
  EXPECT_GE(longest, 0.2 - 1e-12);
  EXPECT_EQ(state.pose.position, target);
  // At the target it stays there, at rest.
  ASSERT_TRUE(device.read(state));
  EXPECT_EQ(state.pose.position, target);
  EXPECT_EQ(state.velocity_mmps, Eigen::Vector3d::Zero());
}

TEST(MouseDevice, TurnsToTheTargetAtTheAngularSpeedLimit) {
  const Eigen::Vector3d start(0.0, 0.0, 50.0);
  MouseDevice device(start);
  device.twistBy(Eigen::Vector3d(0.0, 0.0, 2.0), kPi / 2);  // the axis's length does not matter
  const Eigen::Quaterniond target = device.target().orientation;
  EXPECT_LT((target * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_EQ(device.target().position, start);  // about an axis through the tip
  // 3 rad/s at 1 kHz: 3 mrad a read, so 90 degrees take ceil(1.5708 / 0.003) = 524 reads.
  const int expected =
      static_cast<int>(std::ceil((kPi / 2) / (MouseDevice::kMaxAngularSpeed_radps * 1e-3)));
  ASSERT_EQ(expected, 524);
  DeviceState state;
  Eigen::Quaterniond last = Eigen::Quaterniond::Identity();
  double largest = 0.0;
  int reads = 0;
  while (state.pose.orientation.coeffs() != target.coeffs() && reads < 2000) {
    ASSERT_TRUE(device.read(state));
    ++reads;
    largest = std::max(largest, state.pose.orientation.angularDistance(last));
    EXPECT_EQ(state.pose.position, start);
    EXPECT_EQ(state.velocity_mmps, Eigen::Vector3d::Zero());
    // About z only: the body's z axis stays the world's.
    EXPECT_LT((state.pose.orientation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(),
              1e-12);
    last = state.pose.orientation;
  }
  EXPECT_EQ(reads, expected);
  EXPECT_LE(largest, 3e-3 + 1e-12);
  EXPECT_GE(largest, 3e-3 - 1e-12);
  EXPECT_EQ(state.pose.orientation.coeffs(), target.coeffs());
}

TEST(MouseDevice, TheGraspButtonIsBitZero) {
  MouseDevice device(Eigen::Vector3d(0.0, 0.0, 60.0));
  DeviceState state;
  ASSERT_TRUE(device.read(state));
  EXPECT_EQ(state.buttons, 0u);
  device.setGrasp(true);
  EXPECT_TRUE(device.graspPressed());
  ASSERT_TRUE(device.read(state));
  EXPECT_EQ(state.buttons, 1u);
  EXPECT_TRUE(state.grasp());
  // A move keeps the button as it is.
  device.moveBy(Eigen::Vector3d(0.0, 0.0, 1.0));
  ASSERT_TRUE(device.read(state));
  EXPECT_EQ(state.buttons, 1u);
  device.setGrasp(false);
  EXPECT_FALSE(device.graspPressed());
  ASSERT_TRUE(device.read(state));
  EXPECT_EQ(state.buttons, 0u);
}

TEST(MouseDevice, IgnoresNonFiniteInput) {
  const Eigen::Vector3d start(5.0, -4.0, 30.0);
  MouseDevice device(start);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  device.moveBy(Eigen::Vector3d(nan, 0.0, 0.0));
  device.moveBy(Eigen::Vector3d(0.0, inf, 0.0));
  device.moveBy(Eigen::Vector3d(0.0, 0.0, -inf));
  device.moveBy(Eigen::Vector3d(std::numeric_limits<double>::max(), 0.0, 0.0));  // too far
  device.moveBy(Eigen::Vector3d(1.0, 0.0, 0.0));  // the one good move
  device.twistBy(Eigen::Vector3d(nan, 0.0, 1.0), 0.5);
  device.twistBy(Eigen::Vector3d(0.0, 0.0, 1.0), nan);
  device.twistBy(Eigen::Vector3d(0.0, 0.0, 1.0), inf);
  device.twistBy(Eigen::Vector3d::Zero(), 0.5);  // no axis
  device.twistBy(Eigen::Vector3d(inf, 0.0, 0.0), 0.5);
  EXPECT_EQ(device.target().position, Eigen::Vector3d(start.x() + 1.0, start.y(), start.z()));
  EXPECT_EQ(device.target().orientation.coeffs(), Eigen::Quaterniond::Identity().coeffs());
  // Only the one finite move reached the tip: it heads along +x at the speed limit.
  DeviceState state;
  ASSERT_TRUE(device.read(state));
  EXPECT_TRUE(state.pose.position.allFinite());
  EXPECT_EQ(state.pose.position.y(), start.y());
  EXPECT_EQ(state.pose.position.z(), start.z());
  EXPECT_NEAR(state.pose.position.x() - start.x(), 0.2, 1e-12);
  EXPECT_EQ(state.pose.orientation.coeffs(), Eigen::Quaterniond::Identity().coeffs());
}

TEST(MouseDevice, VelocityIsTheStepOverThePeriod) {
  MouseDevice device(Eigen::Vector3d::Zero(), touchDevice(), 2e-3);
  // 0.8 mm along (0.6, 0.8, 0) at 0.4 mm a read (200 mm/s over 2 ms): 0.4, 0.4, then at rest.
  device.moveBy(Eigen::Vector3d(0.48, 0.64, 0.0));
  const Eigen::Vector3d direction(0.6, 0.8, 0.0);
  DeviceState state;
  ASSERT_TRUE(device.read(state));
  EXPECT_EQ(state.time_s, 0.0);
  EXPECT_LT((state.velocity_mmps - 200.0 * direction).norm(), 1e-9);
  ASSERT_TRUE(device.read(state));
  EXPECT_EQ(state.time_s, 2e-3);
  EXPECT_LT((state.velocity_mmps - 200.0 * direction).norm(), 1e-9);
  EXPECT_EQ(state.pose.position, Eigen::Vector3d(0.48, 0.64, 0.0));
  ASSERT_TRUE(device.read(state));
  EXPECT_EQ(state.time_s, 4e-3);
  EXPECT_EQ(state.velocity_mmps, Eigen::Vector3d::Zero());
  // Half a step: the velocity is half the limit, along the move.
  device.moveBy(Eigen::Vector3d(0.0, 0.0, -0.2));
  ASSERT_TRUE(device.read(state));
  EXPECT_LT((state.velocity_mmps - Eigen::Vector3d(0.0, 0.0, -100.0)).norm(), 1e-9);
}

TEST(MouseDevice, ReadsAndWrenchesAllocateNothing) {
  MouseDevice device(Eigen::Vector3d(0.0, 0.0, 60.0));
  DeviceState state;
  core::Wrench wrench;
  double sum = 0.0;
  const std::size_t before = palpa::test::allocationCountOnThisThread();
  for (int k = 0; k < 10000; ++k) {
    if (k % 10 == 0) device.moveBy(Eigen::Vector3d(0.0, 0.0, 0.5));
    if (k % 100 == 0) device.twistBy(Eigen::Vector3d::UnitX(), 0.01);
    ASSERT_TRUE(device.read(state));
    wrench.force = Eigen::Vector3d(1.0, 2.0, static_cast<double>(k));
    wrench.torque = Eigen::Vector3d(0.0, -static_cast<double>(k), 0.0);
    device.setWrench(wrench);
    sum += device.lastWrench().force.z();
  }
  EXPECT_EQ(palpa::test::allocationCountOnThisThread() - before, 0u);
  // The work was done: 500 mm asked for at 0.05 mm a tick never outruns the limit.
  EXPECT_EQ(state.pose.position, device.target().position);
  EXPECT_EQ(sum, 9999.0 * 10000.0 / 2.0);
  EXPECT_EQ(device.lastWrench().force, Eigen::Vector3d(1.0, 2.0, 9999.0));
  EXPECT_EQ(device.lastWrench().torque, Eigen::Vector3d(0.0, -9999.0, 0.0));
}

TEST(MouseDevice, AConcurrentReaderNeverSeesATornTarget) {
  // A 1 s period allows 200 mm a read: the tip lands on whatever target it took, so each read
  // shows the handed-over struct itself. The writer moves along (1, 1, 1), whose coordinates
  // take the same additions and stay bit-equal; a target torn between two writes would have
  // coordinates 1 um or more apart.
  const Eigen::Vector3d start(5.0, 5.0, 5.0);
  MouseDevice device(start, touchDevice(), 1.0);
  std::atomic<bool> readerStarted{false};
  std::atomic<bool> writerDone{false};
  std::thread writer([&] {
    while (!readerStarted.load(std::memory_order_acquire)) std::this_thread::yield();
    for (int k = 0; k < 10000; ++k) device.moveBy(Eigen::Vector3d(1e-3, 1e-3, 1e-3));
    writerDone.store(true, std::memory_order_release);
  });
  DeviceState state;
  long reads = 0;
  long torn = 0;
  long backwards = 0;
  double previous = start.x();
  readerStarted.store(true, std::memory_order_release);
  long failed = 0;
  for (;;) {
    const bool done = writerDone.load(std::memory_order_acquire);
    // No ASSERT here: returning early would leave the writer joinable.
    if (!device.read(state)) ++failed;
    ++reads;
    const Eigen::Vector3d& p = state.pose.position;
    if (std::abs(p.x() - p.y()) > 1e-9 || std::abs(p.x() - p.z()) > 1e-9) ++torn;
    if (p.x() < previous) ++backwards;  // the reader gets the newest target, never an older one
    previous = p.x();
    if (done) break;  // read once more after the last write
  }
  writer.join();
  EXPECT_EQ(failed, 0);
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(backwards, 0);
  EXPECT_GE(reads, 1);
  EXPECT_EQ(state.pose.position, device.target().position);
  EXPECT_NEAR(state.pose.position.x(), 15.0, 1e-9);
}

TEST(MouseDevice, DrivesAGraspThroughTheServoLoopWithoutAllocating) {
  SphereScene scene;
  // 1 mm above the sphere's top: within the 5 mm capture distance.
  MouseDevice device(Eigen::Vector3d(0.0, 0.0, 46.0), phantomPremium15_6Dof());
  ServoLoop loop(device, scene.bvh, inlineTools());
  for (int k = 0; k < 10; ++k) loop.tick();
  EXPECT_EQ(loop.tools().state(), ToolState::Free);
  device.setGrasp(true);
  // The inline build allocates on this thread, as set-up may.
  while (loop.tools().state() != ToolState::Grasping) {
    loop.tick();
    ASSERT_LT(loop.tickCount(), 1000u);
  }
  const std::size_t before = palpa::test::allocationCountOnThisThread();
  // Pull 10 mm up over 10 s: the UI's moves and the servo's ticks interleaved on one thread.
  for (int k = 0; k < 10000; ++k) {
    device.moveBy(Eigen::Vector3d(0.0, 0.0, 1e-3));
    loop.tick();
  }
  EXPECT_EQ(palpa::test::allocationCountOnThisThread() - before, 0u);
  EXPECT_EQ(loop.tools().state(), ToolState::Grasping);
  // 1 mm/s is far under the limit, so the tip is where the UI put it; the tissue pulls back.
  EXPECT_NEAR(device.target().position.z(), 56.0, 1e-9);
  EXPECT_LT(device.lastWrench().force.z(), -100.0);
}

TEST(ServoLoop, PublishesItsNewestSampleForTheHud) {
  SphereScene scene;
  MouseDevice device(Eigen::Vector3d(0.0, 0.0, 46.0), phantomPremium15_6Dof());
  ServoLoop loop(device, scene.bvh, inlineTools());
  EXPECT_FALSE(loop.latestSample().take());  // nothing ticked, nothing published
  device.setGrasp(true);
  const int ticks = 1500;
  for (int k = 0; k < ticks; ++k) {
    if (k >= 100) device.moveBy(Eigen::Vector3d(0.0, 0.0, 5e-3));  // 7 mm up
    loop.tick();
  }
  ASSERT_TRUE(loop.latestSample().take());
  const ServoSample& newest = loop.latestSample().front();
  EXPECT_EQ(newest.tick, static_cast<std::uint64_t>(ticks - 1));
  std::vector<ServoSample> ring(2048);
  ASSERT_EQ(loop.samples().pop(ring.data(), ring.size()), static_cast<std::size_t>(ticks));
  const ServoSample& last = ring[ticks - 1];
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(newest.force_mN[i], last.force_mN[i]);
    EXPECT_EQ(newest.simForce_mN[i], last.simForce_mN[i]);
    EXPECT_EQ(newest.position_mm[i], last.position_mm[i]);
  }
  EXPECT_EQ(newest.tool, ToolState::Grasping);
  EXPECT_EQ(newest.graspId, last.graspId);
  EXPECT_LT(newest.force_mN[2], -100.0);     // a real pull, not zeros compared with zeros
  EXPECT_FALSE(loop.latestSample().take());  // taken already, and no tick since
}

}  // namespace
}  // namespace palpa::haptics
