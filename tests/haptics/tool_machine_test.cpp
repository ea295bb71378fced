// The tools' state machine on the paper's sphere (radius 45 mm, centred at the origin):
// grasp, twist and probe transitions, the probe's one-sided contact and its proxy, and the
// lattice handed over from the builder thread without the servo thread allocating.
#include "palpa/haptics/tool_machine.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "alloc_counter.h"
#include "palpa/core/procedural_shapes.h"

namespace palpa::haptics {
namespace {

struct SphereScene {
  core::TriangleMesh mesh = core::makeSphere(45.0, 24);
  core::MeshBvh bvh{mesh};
};

ToolSettings inlineTools(ToolMode mode = ToolMode::Grasp) {
  ToolSettings t;
  t.mode = mode;
  t.buildBeside = false;
  return t;
}

DeviceState at(const Eigen::Vector3d& p, bool button) {
  DeviceState s;
  s.pose.position = p;
  s.buttons = button ? 1u : 0u;
  return s;
}

TEST(ToolMachine, GraspPullReleaseRelaxAndDrop) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, inlineTools());
  const Eigen::Vector3d top(0, 0, 46.0);
  EXPECT_EQ(tools.update(at(top, false)).events, 0u);
  EXPECT_EQ(tools.state(), ToolState::Free);
  EXPECT_EQ(tools.grasp(), nullptr);

  // Inline, the build reaches the tools on the tick that asks for it.
  ToolOutput out = tools.update(at(top, true));
  EXPECT_EQ(out.events, kGraspStarted | kBuildHandedOver);
  EXPECT_EQ(tools.state(), ToolState::Grasping);
  ASSERT_NE(tools.grasp(), nullptr);
  EXPECT_EQ(tools.graspId(), 1u);
  for (int k = 1; k <= 500; ++k) {
    out = tools.update(at(top + Eigen::Vector3d(0, 0, 5.0 * k / 500.0), true));
    EXPECT_EQ(out.events, 0u);
  }
  // Pulled 5 mm up: the tissue pulls the hand back down.
  EXPECT_LT(out.wrench.force.z(), -100.0);
  EXPECT_NEAR(out.wrench.force.head<2>().norm(), 0.0, 1e-6 * out.wrench.force.norm());

  out = tools.update(at(top + Eigen::Vector3d(0, 0, 5.0), false));
  EXPECT_EQ(out.events, kGraspEnded);
  EXPECT_EQ(tools.state(), ToolState::Relaxing);
  EXPECT_EQ(out.wrench.force.norm(), 0.0);
  int ticks = 0;
  while (tools.state() == ToolState::Relaxing && ticks < 20000) {
    out = tools.update(at(top + Eigen::Vector3d(0, 0, 20.0), false));
    EXPECT_EQ(out.wrench.force.norm(), 0.0);
    ++ticks;
  }
  EXPECT_EQ(out.events, kLatticeDropped);
  EXPECT_EQ(tools.state(), ToolState::Free);
  EXPECT_EQ(tools.grasp(), nullptr);
  EXPECT_GT(ticks, 100);  // it relaxes for a while, then is dropped
}

TEST(ToolMachine, ButtonFarFromTheSurfaceMissesOnceAndDoesNotRetry) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, inlineTools());
  const Eigen::Vector3d far(0, 0, 60.0);
  EXPECT_EQ(tools.update(at(far, true)).events, kGraspMissed | kBuildHandedOver);
  EXPECT_EQ(tools.state(), ToolState::Free);
  // Held, the button does not try again every tick, even once the surface is near.
  EXPECT_EQ(tools.update(at(Eigen::Vector3d(0, 0, 46.0), true)).events, 0u);
  EXPECT_EQ(tools.update(at(Eigen::Vector3d(0, 0, 46.0), false)).events, 0u);
  EXPECT_EQ(tools.update(at(Eigen::Vector3d(0, 0, 46.0), true)).events,
            kGraspStarted | kBuildHandedOver);
}

TEST(ToolMachine, ProbeModeIgnoresTheButton) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, inlineTools(ToolMode::Probe));
  EXPECT_EQ(tools.update(at(Eigen::Vector3d(0, 0, 46.0), true)).events, 0u);
  EXPECT_EQ(tools.state(), ToolState::Free);
}

TEST(ToolMachine, ProbeContactIsOneSided) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, inlineTools(ToolMode::Probe));
  // Down from 50 mm to 40 mm (5 mm into the tissue), then back up to 50 mm.
  int started = 0, ended = 0;
  double lastPush = 0.0;
  for (int k = 0; k <= 2000; ++k) {
    const double z = k <= 1000 ? 50.0 - 10.0 * k / 1000.0 : 40.0 + 10.0 * (k - 1000) / 1000.0;
    const ToolOutput out = tools.update(at(Eigen::Vector3d(0, 0, z), false));
    started += (out.events & kContactStarted) != 0;
    ended += (out.events & kContactEnded) != 0;
    if ((out.events & kContactStarted) != 0) {
      EXPECT_NEAR(z, 45.0, 0.05);  // within a tick of crossing the surface
    }
    if ((out.events & kContactEnded) != 0) {
      EXPECT_GE(z, 44.0);  // on the way back out, once the tissue stops pushing
    }
    if (tools.state() == ToolState::Probing) {
      // Pushing in, the tissue only ever pushes back out.
      EXPECT_GE(out.wrench.force.z(), -1.0);
      if (k == 1000) lastPush = out.wrench.force.z();
    } else {
      EXPECT_EQ(out.wrench.force.norm(), 0.0);
    }
  }
  EXPECT_EQ(started, 1);
  EXPECT_EQ(ended, 1);
  EXPECT_GT(lastPush, 100.0);  // 5 mm into 5 kPa tissue: hundreds of mN
  EXPECT_TRUE(tools.state() == ToolState::Relaxing || tools.state() == ToolState::Free);
}

TEST(ToolMachine, ProbeCannotPassThroughTheSphere) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, inlineTools(ToolMode::Probe));
  const double maxDepth = tools.probeMaxDepth_mm();
  ASSERT_EQ(maxDepth, 10.0);  // a quarter of the 4-cell, 10 mm region
  const double wall = tools.settings().wallStiffness_mNpmm;
  // Straight down the axis, from 60 mm above the centre to 60 mm below: through the whole
  // sphere and out the far side, 1 mm per 10 ticks.
  int started = 0;
  double lastForce = 0.0;
  for (int k = 0; k <= 1200; ++k) {
    const double z = 60.0 - 0.1 * k;
    const ToolOutput out = tools.update(at(Eigen::Vector3d(0, 0, z), false));
    started += (out.events & kContactStarted) != 0;
    EXPECT_EQ(out.events & kContactEnded, 0u) << "z = " << z;
    if (z < 44.5) {
      ASSERT_EQ(tools.state(), ToolState::Probing) << "z = " << z;
      // The proxy stays on the entry side, no deeper than the lattice can take.
      const double proxyDepth = -(tools.proxy() - tools.contactPoint()).dot(tools.contactNormal());
      EXPECT_LE(proxyDepth, maxDepth + 1e-9) << "z = " << z;
      EXPECT_GT(tools.contactPoint().z(), 44.0);
      // The force pushes the tip back out the way it came, and past the proxy's depth at
      // least as hard as the wall.
      const double excess = (tools.proxy() - Eigen::Vector3d(0, 0, z)).norm();
      EXPECT_GT(out.wrench.force.z(), 0.0) << "z = " << z;
      EXPECT_GE(out.wrench.force.dot(tools.contactNormal()), 0.99 * wall * excess) << "z = " << z;
      lastForce = out.wrench.force.z();
    }
  }
  EXPECT_EQ(started, 1);
  // At 60 mm below the centre the tip is 105 mm deep: 95 mm of it against the wall.
  EXPECT_GT(lastForce, wall * (105.0 - maxDepth));
}

TEST(ToolMachine, FastRetractKeepsTheContactUntilTheTipIsOut) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, inlineTools(ToolMode::Probe));
  // In 8 mm at 100 mm/s, then out at 500 mm/s: the lattice lags behind the tip, but it never
  // pulls it in, and the contact lasts until the tip is back above where it entered.
  double z = 47.0;
  int ended = 0;
  for (int k = 0; k < 100; ++k) tools.update(at(Eigen::Vector3d(0, 0, z -= 0.1), false));
  ASSERT_EQ(tools.state(), ToolState::Probing);
  while (z < 47.0) {
    z += 0.5;
    const ToolOutput out = tools.update(at(Eigen::Vector3d(0, 0, z), false));
    ended += (out.events & kContactEnded) != 0;
    if ((out.events & kContactEnded) != 0) {
      EXPECT_GT(z, tools.contactPoint().z());
    }
    if (tools.state() == ToolState::Probing) {
      EXPECT_GE(out.wrench.force.dot(tools.contactNormal()), 0.0) << "z = " << z;
    }
  }
  EXPECT_EQ(ended, 1);
  // Straight back in: a new contact, and the tissue pushes again.
  int started = 0;
  ToolOutput out;
  for (int k = 0; k < 60; ++k) {
    out = tools.update(at(Eigen::Vector3d(0, 0, z -= 0.1), false));
    started += (out.events & kContactStarted) != 0;
  }
  EXPECT_EQ(started, 1);
  EXPECT_GT(out.wrench.force.z(), 100.0);
}

TEST(ToolMachine, ReentryFromExactlyTheSurfaceIsDetected) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, inlineTools(ToolMode::Probe));
  double z = 46.0;
  for (int k = 0; k < 50; ++k) tools.update(at(Eigen::Vector3d(0, 0, z -= 0.1), false));
  ASSERT_EQ(tools.state(), ToolState::Probing);
  const double entry = tools.contactPoint().z();
  // Back out to just above the entry point, where the contact ends, then in again.
  while (tools.state() == ToolState::Probing) {
    tools.update(at(Eigen::Vector3d(0, 0, z += 0.02), false));
  }
  EXPECT_LT(z, entry + 0.03);
  int started = 0;
  ToolOutput out;
  for (int k = 0; k < 70; ++k) {
    out = tools.update(at(Eigen::Vector3d(0, 0, z -= 0.1), false));
    started += (out.events & kContactStarted) != 0;
  }
  EXPECT_EQ(started, 1);
  EXPECT_GT(out.wrench.force.z(), 100.0);
}

TEST(ToolMachine, ProbePushesBackWhileItsLatticeIsBuiltBesideTheLoop) {
  SphereScene scene;
  ToolSettings settings = inlineTools(ToolMode::Probe);
  settings.buildBeside = true;
  ToolMachine tools(scene.bvh, settings);
  tools.update(at(Eigen::Vector3d(0, 0, 46.0), false));
  // Enter and hold 2 mm deep at once, before the builder can have answered.
  ToolOutput out = tools.update(at(Eigen::Vector3d(0, 0, 44.9), false));
  ASSERT_EQ(out.events, kContactStarted);  // asked for, not yet handed over
  EXPECT_EQ(tools.grasp(), nullptr);
  const Eigen::Vector3d n = tools.contactNormal();
  const double depth = -(Eigen::Vector3d(0, 0, 44.9) - tools.contactPoint()).dot(n);
  EXPECT_NEAR(out.wrench.force.dot(n), tools.probeStiffness_mNpmm() * depth, 1e-9);
  EXPECT_EQ(tools.probeStiffness_mNpmm(), 4.0 * 5.0 * 10.0);  // 4 E L
  for (int k = 0; k < 5000 && tools.grasp() == nullptr; ++k) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
    out = tools.update(at(Eigen::Vector3d(0, 0, 44.9), false));
    EXPECT_GT(out.wrench.force.z(), 0.0);
  }
  ASSERT_NE(tools.grasp(), nullptr);  // handed over, mid-contact
  EXPECT_EQ(tools.state(), ToolState::Probing);
}

TEST(ToolMachine, ButtonHeldAfterAMissStillProbes) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, inlineTools());
  EXPECT_EQ(tools.update(at(Eigen::Vector3d(0, 0, 60.0), true)).events,
            kGraspMissed | kBuildHandedOver);
  int started = 0;
  ToolOutput out;
  for (double z = 60.0; z > 40.0; z -= 0.1) {
    out = tools.update(at(Eigen::Vector3d(0, 0, z), true));
    started += (out.events & kContactStarted) != 0;
  }
  EXPECT_EQ(started, 1);
  EXPECT_EQ(tools.state(), ToolState::Probing);
  EXPECT_GT(out.wrench.force.z(), 100.0);
}

TEST(ToolMachine, APressOnABadReadingIsNotLost) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, inlineTools());
  tools.update(at(Eigen::Vector3d(0, 0, 46.0), false));
  EXPECT_EQ(tools.update(at(Eigen::Vector3d(std::nan(""), 0, 46.0), true)).fresh, false);
  EXPECT_EQ(tools.update(at(Eigen::Vector3d(0, 0, 46.0), true)).events,
            kGraspStarted | kBuildHandedOver);
}

TEST(ToolMachine, GraspingFromAProbeKeepsProbingUntilTheGraspIsHandedOver) {
  SphereScene scene;
  ToolSettings settings = inlineTools();
  settings.buildBeside = true;
  ToolMachine tools(scene.bvh, settings);
  double z = 46.0;
  for (int k = 0; k < 30; ++k) {
    tools.update(at(Eigen::Vector3d(0, 0, z -= 0.1), false));
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  ASSERT_EQ(tools.state(), ToolState::Probing);
  // The probe's own lattice handed over and stepping for 20 ticks before the press, however
  // loaded the machine (its first ticks start from rest).
  for (int k = 0; k < 20000 && tools.grasp() == nullptr; ++k) {
    tools.update(at(Eigen::Vector3d(0, 0, z), false));
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  ASSERT_NE(tools.grasp(), nullptr);
  for (int k = 0; k < 20; ++k) tools.update(at(Eigen::Vector3d(0, 0, z), false));
  ToolOutput out = tools.update(at(Eigen::Vector3d(0, 0, z), true));
  std::uint32_t events = out.events;
  for (int k = 0; k < 5000 && tools.state() == ToolState::Probing; ++k) {
    EXPECT_GT(out.wrench.force.z(), 0.0);  // the probe still pushes while the grasp is built
    std::this_thread::sleep_for(std::chrono::microseconds(100));
    out = tools.update(at(Eigen::Vector3d(0, 0, z), true));
    events |= out.events;
  }
  EXPECT_EQ(tools.state(), ToolState::Grasping);
  EXPECT_EQ(events & (kGraspStarted | kContactEnded), kGraspStarted | kContactEnded);
}

TEST(ToolMachine, TwistHoldsTheGripPointAndTurnsTheTissue) {
  SphereScene scene;
  const Eigen::Vector3d top(0, 0, 46.0);
  // The same motion in both modes: 4 mm sideways and 30 degrees about the vertical.
  auto run = [&](ToolMode mode) {
    ToolMachine tools(scene.bvh, inlineTools(mode));
    tools.update(at(top, true));
    ToolOutput out;
    for (int k = 1; k <= 500; ++k) {
      DeviceState s = at(top + Eigen::Vector3d(4.0 * k / 500.0, 0, 0), true);
      s.pose.orientation = Eigen::AngleAxisd(0.5236 * k / 500.0, Eigen::Vector3d::UnitZ());
      out = tools.update(s);
    }
    return out.wrench;
  };
  const core::Wrench grasp = run(ToolMode::Grasp);
  const core::Wrench twist = run(ToolMode::Twist);
  // Both resist the twist about z.
  EXPECT_LT(grasp.torque.z(), -10.0);
  EXPECT_LT(twist.torque.z(), -10.0);
  // The grasp also resists the sideways pull through the tissue; the twist holds the hand at
  // the grip point with its own spring instead.
  EXPECT_LT(grasp.force.x(), -50.0);
  const double hold = ToolSettings{}.twistHoldStiffness_mNpmm;
  EXPECT_NEAR((twist.force - Eigen::Vector3d(-4.0 * hold, 0, 0)).norm(), 0.0, 1e-9);
}

TEST(ToolMachine, AReplayHandsEachBuildOverOnItsRecordedTick) {
  SphereScene scene;
  const Eigen::Vector3d top(0, 0, 46.0);
  ToolSettings settings = inlineTools();
  // As a live session recorded them: the press on tick 1, its lattice handed over on tick 4;
  // the probe's (tick 30) and the second grasp's (tick 40) on ticks 33 and 43.
  settings.handoverTicks = {4, 33, 43};
  ToolMachine tools(scene.bvh, settings);
  EXPECT_EQ(tools.update(at(top, false)).events, 0u);  // tick 0
  EXPECT_EQ(tools.update(at(top, true)).events, 0u);   // tick 1: asked for
  for (int k = 2; k <= 3; ++k) {
    const ToolOutput out = tools.update(at(top, true));
    EXPECT_EQ(out.events, 0u) << "tick " << k;
    EXPECT_EQ(out.wrench.force.norm(), 0.0) << "tick " << k;
    EXPECT_EQ(tools.state(), ToolState::Building) << "tick " << k;
  }
  EXPECT_EQ(tools.update(at(top, true)).events, kGraspStarted | kBuildHandedOver);  // tick 4
  EXPECT_EQ(tools.state(), ToolState::Grasping);
  EXPECT_EQ(tools.graspId(), 1u);
  // Let go (tick 5) and relax up to tick 28, then touch down 1 mm inside the top (tick 30).
  tools.update(at(top, false));
  for (int k = 6; k <= 28; ++k) tools.update(at(top + Eigen::Vector3d(0, 0, 5), false));
  tools.update(at(Eigen::Vector3d(0, 0, 45.5), false));  // tick 29: outside, in the band
  EXPECT_EQ(tools.update(at(Eigen::Vector3d(0, 0, 44.0), false)).events, kContactStarted);
  for (int k = 31; k <= 32; ++k) {
    tools.update(at(Eigen::Vector3d(0, 0, 44.0), false));
    EXPECT_EQ(tools.grasp(), nullptr) << "tick " << k;  // the penalty carries the contact
    EXPECT_EQ(tools.state(), ToolState::Probing) << "tick " << k;
  }
  EXPECT_EQ(tools.update(at(Eigen::Vector3d(0, 0, 44.0), false)).events, kBuildHandedOver);
  EXPECT_EQ(tools.graspId(), 2u);  // tick 33: the probe's lattice
  // Back out (tick 34), and a second grasp, pressed on tick 40, is met on tick 43.
  for (int k = 34; k <= 39; ++k) tools.update(at(top + Eigen::Vector3d(0, 0, 5), false));
  tools.update(at(top, true));
  for (int k = 41; k <= 42; ++k) {
    tools.update(at(top, true));
    EXPECT_EQ(tools.state(), ToolState::Building) << "tick " << k;
  }
  EXPECT_EQ(tools.update(at(top, true)).events, kGraspStarted | kBuildHandedOver);
  EXPECT_EQ(tools.graspId(), 3u);
}

TEST(ToolMachine, AReplayedBuildLetGoOfBeforeItsTickIsDropped) {
  SphereScene scene;
  const Eigen::Vector3d top(0, 0, 46.0);
  ToolSettings settings = inlineTools();
  settings.handoverTicks = {3};  // pressed on tick 0, let go on tick 2, handed over on tick 3
  ToolMachine tools(scene.bvh, settings);
  tools.update(at(top, true));
  tools.update(at(top, true));
  tools.update(at(top, false));
  EXPECT_EQ(tools.state(), ToolState::Building);  // no lattice yet to let go of
  EXPECT_EQ(tools.update(at(top, false)).events, kBuildHandedOver);
  EXPECT_EQ(tools.state(), ToolState::Free);
  EXPECT_EQ(tools.grasp(), nullptr);
}

TEST(ToolMachine, BesideBuildHandsOverWithoutAllocatingOnTheServoThread) {
  SphereScene scene;
  ToolSettings settings = inlineTools();
  settings.buildBeside = true;
  ToolMachine tools(scene.bvh, settings);
  const Eigen::Vector3d top(0, 0, 46.0);
  tools.update(at(top, false));
  const std::size_t before = palpa::test::allocationCountOnThisThread();
  int building = 0;
  ToolOutput out = tools.update(at(top, true));
  EXPECT_EQ(tools.state(), ToolState::Building);
  for (int k = 0; k < 5000 && tools.state() == ToolState::Building; ++k) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
    out = tools.update(at(top, true));
    ++building;
  }
  ASSERT_EQ(tools.state(), ToolState::Grasping);
  EXPECT_EQ(out.events, kGraspStarted | kBuildHandedOver);
  for (int k = 1; k <= 300; ++k) tools.update(at(top + Eigen::Vector3d(0, 0, 0.01 * k), true));
  tools.update(at(top, false));
  for (int k = 0; k < 20000 && tools.state() != ToolState::Free; ++k) {
    tools.update(at(top + Eigen::Vector3d(0, 0, 20), false));
  }
  EXPECT_EQ(tools.state(), ToolState::Free);
  EXPECT_EQ(palpa::test::allocationCountOnThisThread() - before, 0u);
  EXPECT_GE(building, 1);
}

}  // namespace
}  // namespace palpa::haptics
