// The grasper's jaws through the tools' state machine, on the tissue sphere (radius 45 mm,
// glued below z = -40) grasped on top: the grip a binary button ramps and a gripper sets,
// the contact at the jaws' centre as they slide, the tissue slipping out, crush and tear.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "palpa/core/procedural_shapes.h"
#include "palpa/haptics/tool_machine.h"

namespace palpa::haptics {
namespace {

struct SphereScene {
  core::TriangleMesh mesh = core::makeSphere(45.0, 24);
  core::MeshBvh bvh{mesh};
};

ToolSettings jawTools() {
  ToolSettings t;
  t.buildBeside = false;
  core::applyModel(core::GraspModel::Tissue, core::kTissuePoissonRatio, t.grasp);
  t.grasp.support = {true, -40.0};
  return t;
}

DeviceState at(const Eigen::Vector3d& p, bool button, double grip_mN = NAN) {
  DeviceState s;
  s.pose.position = p;
  s.buttons = button ? 1u : 0u;
  s.grip_mN = grip_mN;
  return s;
}

const Eigen::Vector3d kTop(0, 0, 45.0);

TEST(JawTool, ABinaryButtonRampsTheGripToItsSetValue) {
  SphereScene scene;
  ToolSettings settings = jawTools();
  settings.gripForce_mN = 5000.0;
  settings.gripRamp_s = 0.2;  // 200 ticks of 1 ms
  ToolMachine tools(scene.bvh, settings);
  EXPECT_EQ(tools.update(at(kTop, false)).grip_mN, 0.0);
  EXPECT_EQ(tools.jawClosure(), 0.0);
  for (int k = 1; k <= 250; ++k) {
    const ToolOutput out = tools.update(at(kTop, true));
    const double expected = 5000.0 * std::min(1.0, k / 200.0);
    ASSERT_NEAR(out.grip_mN, expected, 1e-6) << k;
    ASSERT_NEAR(tools.grasp()->grip_mN(), expected, 1e-6) << k;
  }
  EXPECT_EQ(tools.jawClosure(), 1.0);
  // Let go, the jaws open over the same time.
  for (int k = 1; k <= 100; ++k) tools.update(at(kTop, false));
  EXPECT_NEAR(tools.grip_mN(), 2500.0, 1e-6);
  EXPECT_NEAR(tools.jawClosure(), 0.5, 1e-9);
}

TEST(JawTool, AGripperReadingClosesTheJawsDirectly) {
  SphereScene scene;
  ToolSettings settings = jawTools();
  settings.gripForce_mN = 6000.0;
  ToolMachine tools(scene.bvh, settings);
  DeviceState s = at(kTop, true);
  s.gripper = 0.25;
  EXPECT_NEAR(tools.update(s).grip_mN, 1500.0, 1e-9);
  EXPECT_EQ(tools.jawClosure(), 0.25);
  // A device's own pinch force replaces the set one.
  s.grip_mN = 2000.0;
  s.gripper = 1.0;
  EXPECT_NEAR(tools.update(s).grip_mN, 2000.0, 1e-9);
}

TEST(JawTool, TheTissueSlipsOutOfTheJawsAndTheForceDrops) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, jawTools());
  tools.update(at(kTop, true, 10.0));  // held at 10 mN: 2 mu F = 16 mN
  double before = 0.0;
  std::uint32_t events = 0;
  int slippedAt = -1;
  for (int k = 1; k <= 4000 && slippedAt < 0; ++k) {
    const Eigen::Vector3d tip = kTop + Eigen::Vector3d(20.0 * k / 4000, 0, 0);
    const ToolOutput out = tools.update(at(tip, true, 10.0));
    events |= out.events;
    if ((out.events & kSlipped) != 0) {
      slippedAt = k;
      EXPECT_EQ(out.events & kGraspEnded, kGraspEnded);
      EXPECT_EQ(out.wrench.force.norm(), 0.0);
      break;
    }
    before = out.wrench.force.head<2>().norm();
    // While held the contact is the jaws' centre: the tip less the slide (x only).
    const double slid = tools.grasp()->slip().x();
    EXPECT_NEAR(tools.proxy().x(), tip.x() + slid, 1e-9);
  }
  ASSERT_GT(slippedAt, 0);
  EXPECT_EQ(events & (kCrushed | kTorn), 0u);
  EXPECT_NEAR(before, 2.0 * 0.8 * 10.0, 0.03 * 16.0);  // held at the limit until then
  EXPECT_EQ(tools.state(), ToolState::Relaxing);
  // The button still held, the jaws hold nothing more, and do not grasp again.
  for (int k = 0; k < 50; ++k) {
    const ToolOutput out = tools.update(at(kTop + Eigen::Vector3d(20, 0, 0), true, 10.0));
    EXPECT_EQ(out.wrench.force.norm(), 0.0);
    EXPECT_EQ(out.events & kGraspStarted, 0u);
  }
}

// The jaws close along the stylus's y: a retraction (up the shaft, +z) pulls the bite out of
// them and is held by friction alone, a pull across the faces (y) by the jaws.
TEST(JawTool, ALooseGripLetsARetractionSlipButHoldsAPullAcrossTheFaces) {
  SphereScene scene;
  auto pull = [&](const Eigen::Vector3d& by) {
    ToolMachine tools(scene.bvh, jawTools());
    tools.update(at(kTop, true, 50.0));  // held at 50 mN: 2 mu F = 80 mN
    std::uint32_t events = 0;
    double peak = 0.0;
    for (int k = 1; k <= 3000; ++k) {
      const ToolOutput out = tools.update(at(kTop + by * (k / 3000.0), true, 50.0));
      events |= out.events;
      peak = std::max(peak, out.wrench.force.norm());
    }
    return std::pair<std::uint32_t, double>(events, peak);
  };
  const auto [up, upPeak] = pull(Eigen::Vector3d(0, 0, 15));
  EXPECT_EQ(up & kSlipped, kSlipped);
  EXPECT_LT(upPeak, 1.05 * 80.0);
  const auto [across, acrossPeak] = pull(Eigen::Vector3d(0, 15, 0));
  EXPECT_EQ(across & kSlipped, 0u);
  EXPECT_GT(acrossPeak, 1.5 * 80.0);  // held beyond the friction limit (132 mN)
}

TEST(JawTool, CrushIsRecordedOnceWhenTheJawPressurePassesTheThreshold) {
  SphereScene scene;
  ToolSettings settings = jawTools();
  settings.grasp.jaws.crush_kPa = 200.0;
  ToolMachine tools(scene.bvh, settings);
  tools.update(at(kTop, true, 1000.0));
  // The jaw's face, pi r^2 (the bonded patch is cut smaller, a stiffness correction).
  const double area = M_PI * settings.grasp.jawRadius_mm * settings.grasp.jawRadius_mm;
  int crushes = 0;
  double pressureAtCrush = 0.0, damage = 0.0;
  // The grip raised by 10 mN a tick to 3 times the crush grip.
  for (int k = 1; k <= 3000; ++k) {
    const double grip = 1000.0 + 10.0 * k;
    const ToolOutput out = tools.update(at(kTop, true, grip));
    if ((out.events & kCrushed) != 0) {
      ++crushes;
      pressureAtCrush = grip / area;
      damage = out.damage;
    } else {
      EXPECT_EQ(out.damage, 0.0);
    }
    if (grip / area > 3.0 * 200.0) break;
  }
  EXPECT_EQ(crushes, 1);
  EXPECT_GT(pressureAtCrush, 200.0);
  EXPECT_LT(pressureAtCrush, 200.0 + 10.0 / area + 1e-9);
  EXPECT_NEAR(damage, pressureAtCrush / 200.0, 1e-12);
  EXPECT_EQ(tools.state(), ToolState::Grasping);  // a crush does not let go
}

TEST(JawTool, TearLetsGoWhenTheStrainPassesTheThreshold) {
  SphereScene scene;
  ToolSettings settings = jawTools();
  settings.grasp.jaws.tearStrain = 0.05;  // reached within a few mm of pull
  ToolMachine tools(scene.bvh, settings);
  // Grasped from 3 mm above: the jaws hold the surface 3 mm below the tip.
  const Eigen::Vector3d above(0, 0, 3);
  tools.update(at(kTop + above, true, 20000.0));
  double lastStrain = 0.0;
  int toreAt = -1;
  double damage = 0.0;
  for (int k = 1; k <= 6000; ++k) {
    const Eigen::Vector3d tip = kTop + above + Eigen::Vector3d(0, 0, 30.0 * k / 6000);
    const ToolOutput out = tools.update(at(tip, true, 20000.0));
    if ((out.events & kTorn) != 0) {
      toreAt = k;
      damage = out.damage;
      EXPECT_EQ(out.events & kGraspEnded, kGraspEnded);
      EXPECT_EQ(out.wrench.force.norm(), 0.0);
      // Where it tore: the jaws, not the tip.
      EXPECT_NEAR((tools.proxy() - (tip - above)).norm(), 0.0, 1e-6);
      break;
    }
    lastStrain = tools.grasp()->gripStrain();
  }
  ASSERT_GT(toreAt, 0);
  EXPECT_LT(lastStrain, 0.05);
  EXPECT_GT(damage, 1.0);
  EXPECT_LT(damage, 1.01);
  EXPECT_EQ(tools.state(), ToolState::Relaxing);
}

}  // namespace
}  // namespace palpa::haptics
