// Two hands on the liver sharing one lattice (core::Grasp's second grip): each hand's wrench
// is its own bond's, both bonds act in one solve, so pulling with one hand changes what the
// other feels, and the tissue's forces on the hands and its support balance at rest.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "palpa/core/grasp.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/scripted_device.h"
#include "palpa/haptics/servo_loop.h"
#include "palpa/organs/organ_catalog.h"

namespace palpa::organs {
namespace {

const std::string kBuiltIn = std::string(PALPA_SOURCE_DIR) + "/data/organs";

struct TwoHandsOnTheLiver {
  TwoHandsOnTheLiver() : catalog(OrganCatalog::load(kBuiltIn, "")) {
    liver = catalog.find("liver");
    mesh = loadEntryMesh(*liver);
    bvh = std::make_unique<core::MeshBvh>(mesh.mesh);
    applyMaterial(*liver, settings);
    // The liver retract scenario's grasp point on the right lobe for the left hand, and the
    // surface 45 mm towards the left lobe for the right hand.
    left.position = Eigen::Vector3d(-21.3, -2.0, 51.4);
    right.position = bvh->closestPoint(Eigen::Vector3d(24.0, -2.0, 70.0)).point;
  }
  OrganCatalog catalog;
  const OrganEntry* liver = nullptr;
  LoadedMesh mesh;
  std::unique_ptr<core::MeshBvh> bvh;
  core::GraspSettings settings;
  core::Pose left, right;
};

TEST(TwoHands, PullingWithTheRightHandChangesTheForceOnTheHeldLeftOne) {
  TwoHandsOnTheLiver scene;
  core::Grasp grasp(*scene.bvh, scene.settings);
  ASSERT_EQ(grasp.begin(scene.left).status, core::GraspStatus::Started);
  const std::size_t before = test::allocationCountOnThisThread();
  ASSERT_TRUE(grasp.joinSecondGrip(scene.right));
  EXPECT_EQ(test::allocationCountOnThisThread() - before, 0u);  // joining is servo work
  ASSERT_NE(grasp.secondGrip(), nullptr);
  // A jaw's footprint [mm^2], not a point: the first jaws' whole (the liver's surface is near
  // flat over a 5 mm jaw at both points).
  EXPECT_GT(grasp.secondGrip()->bond.area(), 20.0);
  EXPECT_NEAR(grasp.secondGrip()->bond.area(), grasp.gripBond().area(),
              0.05 * grasp.gripBond().area());
  EXPECT_FALSE(grasp.joinSecondGrip(scene.right));  // one second hand at a time

  // The left hand retracts 5 mm up and then holds still; the right grasps where it is.
  core::Pose leftTip = scene.left;
  leftTip.position.z() += 5.0;
  grasp.placeSecondGrip(scene.right);
  const core::Wrench leftAlone = grasp.settle(leftTip);
  const core::Wrench rightHolding = grasp.secondGripWrench();

  // The right hand pulls 10 mm up (z) and sideways away from the left (x), the left still.
  core::Pose rightTip = scene.right;
  rightTip.position += Eigen::Vector3d(10.0, 0.0, 10.0) / std::sqrt(2.0);
  grasp.placeSecondGrip(rightTip);
  const core::Wrench leftAfter = grasp.settle(leftTip);
  const core::Wrench rightPulling = grasp.secondGripWrench();
  const core::Wrench support = grasp.supportWrench();

  const Eigen::Vector3d change = leftAfter.force - leftAlone.force;
  std::printf(
      "left (held 5 mm up): %.1f %.1f %.1f mN; after the right pulls 10 mm: %.1f %.1f %.1f mN "
      "(change %.1f mN); right: %.1f mN holding, %.1f mN pulling; support %.1f %.1f %.1f mN\n",
      leftAlone.force.x(), leftAlone.force.y(), leftAlone.force.z(), leftAfter.force.x(),
      leftAfter.force.y(), leftAfter.force.z(), change.norm(), rightHolding.force.norm(),
      rightPulling.force.norm(), support.force.x(), support.force.y(), support.force.z());
  // The right's own pull is resisted (the tissue pulls its jaws back down and in).
  EXPECT_LT(rightPulling.force.z(), -100.0);
  // The left feels it: the tissue between the hands is stretched towards the right, so the
  // left's jaws are pulled towards +x by more than 5% of the right's pull.
  EXPECT_GT(change.x(), 0.05 * rightPulling.force.norm());
  EXPECT_GT(change.norm(), 0.05 * rightPulling.force.norm());
  // Newton at rest: the tissue's forces on the two jaws and on its support balance.
  const Eigen::Vector3d total = leftAfter.force + rightPulling.force + support.force;
  EXPECT_LT(total.norm(), 1e-3 * rightPulling.force.norm()) << total.transpose();
}

TEST(TwoHands, ASecondHandOffTheSurfaceGetsNoGrip) {
  TwoHandsOnTheLiver scene;
  core::Grasp grasp(*scene.bvh, scene.settings);
  ASSERT_EQ(grasp.begin(scene.left).status, core::GraspStatus::Started);
  core::Pose far = scene.right;
  far.position.z() += 2.0 * scene.settings.captureDistance_mm;
  EXPECT_FALSE(grasp.joinSecondGrip(far));
  EXPECT_EQ(grasp.secondGrip(), nullptr);
  // Without a second grip the second hand feels nothing.
  EXPECT_EQ(grasp.secondGripWrench().force.norm(), 0.0);
  // Joined and let go: the same.
  ASSERT_TRUE(grasp.joinSecondGrip(scene.right));
  grasp.leaveSecondGrip();
  EXPECT_EQ(grasp.secondGrip(), nullptr);
  EXPECT_EQ(grasp.secondGripWrench().force.norm(), 0.0);
}

// The two hands' scripts through one servo loop, every tick's samples kept in order.
struct TwoHandRun {
  TwoHandRun(const TwoHandsOnTheLiver& scene, const std::string& script, double seconds)
      : scripts(haptics::parseHandScripts(script, "two_hands.json")),
        left(scripts.left, haptics::phantomPremium15_6Dof()),
        right(*scripts.right, haptics::phantomPremium15_6Dof()) {
    tools.grasp = scene.settings;
    tools.buildBeside = false;  // inline builds: the same forces every run
    haptics::ServoSettings servo;
    const Eigen::AlignedBox3d bounds = scene.mesh.mesh.bounds();
    servo.deviceOrigin_mm = bounds.center();
    loop = std::make_unique<haptics::ServoLoop>(left, right, *scene.bvh, tools, tools, servo);
    ticks = static_cast<int>(std::lround(seconds * 1000.0));
  }
  // Runs to tick `until` (from where it is), keeping the samples.
  void runTo(int until) {
    for (; done < until; ++done) {
      loop->tick();
      haptics::ServoSample s[2];
      ASSERT_EQ(loop->samples().pop(s, 2), 2u);
      ASSERT_EQ(s[0].hand, 0);
      ASSERT_EQ(s[1].hand, 1);
      ASSERT_EQ(s[0].tick, s[1].tick);
      samples[0].push_back(s[0]);
      samples[1].push_back(s[1]);
    }
  }
  haptics::HandScripts scripts;
  haptics::ScriptedDevice left, right;
  haptics::ToolSettings tools;
  std::unique_ptr<haptics::ServoLoop> loop;
  int ticks = 0;
  int done = 0;
  std::vector<haptics::ServoSample> samples[2];
};

std::string vec(const Eigen::Vector3d& v) {
  char text[96];
  std::snprintf(text, sizeof text, "[%.4f, %.4f, %.4f]", v.x(), v.y(), v.z());
  return text;
}

Eigen::Vector3d simForce(const haptics::ServoSample& s) {
  return Eigen::Vector3d(s.simForce_mN[0], s.simForce_mN[1], s.simForce_mN[2]);
}

TEST(TwoHands, ALeftRetractAndARightProbeOnTheLiverRunInOneLoop) {
  TwoHandsOnTheLiver scene;
  const Eigen::Vector3d l = scene.left.position, r = scene.right.position;
  // Left: grasp, lift 10 mm, hold. Right: from 20 mm above its point, press 4 mm in, hold.
  const std::string script = R"({"left": {"start": {"position_mm": )" +
                             vec(l + Eigen::Vector3d(0, 0, 20)) +
                             R"(}, "steps": [{"grasp_at_mm": )" + vec(l) +
                             R"(, "approach_s": 0.1}, {"move_mm": [0, 0, 10], "over_s": 0.5,
      "ease": true}, {"hold_s": 0.6}]},
      "right": {"start": {"position_mm": )" +
                             vec(r + Eigen::Vector3d(0, 0, 20)) +
                             R"(}, "steps": [{"hold_s": 0.3}, {"move_mm": [0, 0, -24],
      "over_s": 0.4}, {"hold_s": 0.5}]}})";
  TwoHandRun run(scene, script, 1.2);
  run.runTo(run.ticks);
  const haptics::ServoSample& leftEnd = run.samples[0].back();
  const haptics::ServoSample& rightEnd = run.samples[1].back();
  std::printf("left: %s, %.1f mN up-pull resisted; right: %s, %.1f mN pushed back\n",
              haptics::toolStateName(leftEnd.tool), simForce(leftEnd).z(),
              haptics::toolStateName(rightEnd.tool), simForce(rightEnd).z());
  EXPECT_EQ(leftEnd.tool, haptics::ToolState::Grasping);
  EXPECT_EQ(rightEnd.tool, haptics::ToolState::Probing);
  EXPECT_LT(simForce(leftEnd).z(), -100.0);  // the retract is resisted: pulled down
  EXPECT_GT(simForce(rightEnd).z(), 100.0);  // the probe is pushed back out
  // Each hand's own: the probe does not join the grasp's lattice.
  EXPECT_NE(leftEnd.graspId, 0u);
  EXPECT_EQ(run.loop->tools(0).state(), haptics::ToolState::Grasping);
  EXPECT_EQ(run.loop->tools(1).state(), haptics::ToolState::Probing);
}

// Left: grasp, lift 5 mm, hold to the end. Right: grasp 1 mm above its point at 0.8 s, hold,
// then (if `pull`) pull 10 mm up and away from the left over 0.5 s, and hold.
std::string pullScript(const TwoHandsOnTheLiver& scene, bool pull) {
  const Eigen::Vector3d l = scene.left.position;
  const Eigen::Vector3d r = scene.right.position + Eigen::Vector3d(0, 0, 1);
  const std::string move =
      pull ? R"({"move_mm": [7.0711, 0, 7.0711], "over_s": 0.5})" : R"({"hold_s": 0.5})";
  return R"({"left": {"start": {"position_mm": )" + vec(l + Eigen::Vector3d(0, 0, 20)) +
         R"(}, "steps": [{"grasp_at_mm": )" + vec(l) +
         R"(, "approach_s": 0.1}, {"move_mm": [0, 0, 5], "over_s": 0.3, "ease": true},
      {"hold_s": 1.8}]},
      "right": {"start": {"position_mm": )" +
         vec(r + Eigen::Vector3d(0, 0, 20)) + R"(}, "steps": [{"hold_s": 0.7}, {"grasp_at_mm": )" +
         vec(r) + R"(, "approach_s": 0.1}, {"hold_s": 0.2}, )" + move + R"(, {"hold_s": 0.6}]}})";
}

TEST(TwoHands, TheRightHandsJawsJoinTheLeftsLatticeSoThatItsPullIsFeltByTheLeft) {
  TwoHandsOnTheLiver scene;
  TwoHandRun run(scene, pullScript(scene, true), 2.2);
  run.runTo(990);  // the right has held its grip for 0.19 s, before its pull
  const haptics::ServoSample leftBefore = run.samples[0].back();
  const haptics::ServoSample rightBefore = run.samples[1].back();
  ASSERT_EQ(rightBefore.tool, haptics::ToolState::Grasping);
  EXPECT_EQ(rightBefore.graspId, leftBefore.graspId);               // one lattice
  EXPECT_EQ(run.loop->tools(1).state(), haptics::ToolState::Free);  // its own tools sit out
  EXPECT_EQ(run.loop->tools(1).grasp(), nullptr);                   // and built nothing
  run.runTo(2100);                                                  // pulled, then held 0.6 s
  const haptics::ServoSample leftAfter = run.samples[0].back();
  const haptics::ServoSample rightAfter = run.samples[1].back();
  const Eigen::Vector3d change = simForce(leftAfter) - simForce(leftBefore);
  std::printf(
      "left before the right pulls: %.1f %.1f %.1f mN, after: %.1f %.1f %.1f mN (change %.1f mN); "
      "right %.1f mN holding, %.1f mN pulled\n",
      simForce(leftBefore).x(), simForce(leftBefore).y(), simForce(leftBefore).z(),
      simForce(leftAfter).x(), simForce(leftAfter).y(), simForce(leftAfter).z(), change.norm(),
      simForce(rightBefore).norm(), simForce(rightAfter).norm());
  EXPECT_LT(simForce(rightAfter).z(), -100.0);                // the right's pull is resisted
  EXPECT_GT(change.x(), 0.05 * simForce(rightAfter).norm());  // the left is drawn towards it
  // The same run with the right holding instead of pulling: the left's force stays put, so
  // the change above is the right's pull and not the left still settling.
  TwoHandRun still(scene, pullScript(scene, false), 2.2);
  still.runTo(2100);
  const Eigen::Vector3d drift = simForce(still.samples[0].back()) - simForce(leftBefore);
  EXPECT_LT(drift.norm(), 0.2 * change.norm()) << drift.transpose();
}

// The left lets go while the right's jaws, joined to its lattice, stay closed: the right loses
// the grip with the lattice and, its button still down, does not grasp again on its own.
TEST(TwoHands, AJoinedHandThatLosesTheLatticeDoesNotGraspAgainWhileItsButtonStaysDown) {
  TwoHandsOnTheLiver scene;
  const Eigen::Vector3d l = scene.left.position;
  const Eigen::Vector3d r = scene.right.position + Eigen::Vector3d(0, 0, 1);
  const std::string script =
      R"({"left": {"start": {"position_mm": )" + vec(l + Eigen::Vector3d(0, 0, 20)) +
      R"(}, "steps": [{"grasp_at_mm": )" + vec(l) +
      R"(, "approach_s": 0.1}, {"hold_s": 0.8}, {"release": true}, {"hold_s": 0.6}]},
      "right": {"start": {"position_mm": )" +
      vec(r + Eigen::Vector3d(0, 0, 20)) + R"(}, "steps": [{"hold_s": 0.4}, {"grasp_at_mm": )" +
      vec(r) + R"(, "approach_s": 0.1}, {"hold_s": 1.1}]}})";
  TwoHandRun run(scene, script, 1.6);
  run.runTo(1550);
  int started = 0, ended = 0;
  for (const haptics::ServoSample& s : run.samples[1]) {
    started += (s.toolEvents & haptics::kGraspStarted) != 0;
    ended += (s.toolEvents & haptics::kGraspEnded) != 0;
  }
  EXPECT_EQ(started, 1);  // the join
  EXPECT_EQ(ended, 1);    // when the left let go
  EXPECT_TRUE(run.samples[1].back().buttons & 1u);
  EXPECT_EQ(run.loop->tools(1).state(), haptics::ToolState::Free);
  EXPECT_EQ(run.loop->tools(1).grasp(), nullptr);
}

TEST(TwoHands, TicksWithTwoToolsOnOneSharedLatticeAllocateNothing) {
  TwoHandsOnTheLiver scene;
  // The tick on which the right joins the left's lattice, from a first run.
  int join = -1;
  {
    TwoHandRun first(scene, pullScript(scene, true), 2.2);
    first.runTo(900);
    for (std::size_t k = 0; k < first.samples[1].size() && join < 0; ++k) {
      if ((first.samples[1][k].toolEvents & haptics::kGraspStarted) != 0)
        join = static_cast<int>(k);
    }
  }
  ASSERT_GT(join, 10);
  TwoHandRun run(scene, pullScript(scene, true), 2.2);
  run.runTo(join - 5);  // the left holds (its lattice built inline), the right about to join
  ASSERT_EQ(run.loop->tools(0).state(), haptics::ToolState::Grasping);
  haptics::ServoSample s[2];
  const std::size_t before = test::allocationCount();
  for (int k = join - 5; k < 1600; ++k) {  // the right joins, holds, pulls and holds on
    run.loop->tick();
    run.loop->samples().pop(s, 2);
  }
  EXPECT_EQ(test::allocationCount() - before, 0u);
  EXPECT_EQ(s[1].tool, haptics::ToolState::Grasping);
  EXPECT_EQ(s[1].graspId, s[0].graspId);  // on the left's lattice
}

}  // namespace
}  // namespace palpa::organs
