#include "palpa/core/grasp.h"

#include <gtest/gtest.h>

#include <limits>

#include "grasp_scenes.h"
#include "palpa/core/procedural_shapes.h"

namespace palpa::core {
namespace {

TEST(Grasp, TipBeyondTheCaptureDistanceDoesNothing) {
  const TriangleMesh sphere = makeSphere(45.0, 24);
  const MeshBvh bvh(sphere);
  Grasp grasp(bvh, GraspSettings{});
  Pose tip;
  tip.position = Eigen::Vector3d(0, 0, 45.0 + 6.0);
  const GraspStart far = grasp.begin(tip);
  EXPECT_EQ(far.status, GraspStatus::NoContact);
  EXPECT_NEAR(far.distance_mm, 6.0, 0.05);
  EXPECT_EQ(grasp.state(), GraspState::Idle);
  EXPECT_EQ(grasp.step(tip).force.norm(), 0.0);

  tip.position = Eigen::Vector3d(0, 0, 45.0 + 4.0);
  const GraspStart near = grasp.begin(tip);
  ASSERT_EQ(near.status, GraspStatus::Started);
  EXPECT_EQ(grasp.state(), GraspState::Holding);
  // The operation point is the closest surface point: on the sphere, straight below.
  EXPECT_NEAR(grasp.graspPose().position.z(), 45.0, 0.05);
  EXPECT_NEAR(grasp.graspPose().position.head<2>().norm(), 0.0, 1e-9);
}

TEST(Grasp, OperationPointIsTheClosestSurfacePointOffAxis) {
  test::CubeTopScene scene;
  Pose tip;
  tip.position = Eigen::Vector3d(12.0, -7.0, 53.0);
  Grasp grasp(scene.bvh, scene.grasp.settings());
  ASSERT_EQ(grasp.begin(tip).status, GraspStatus::Started);
  EXPECT_NEAR((grasp.graspPose().position - Eigen::Vector3d(12.0, -7.0, 50.0)).norm(), 0.0, 1e-9);
  // The lattice has a node exactly there.
  const int op = grasp.lattice().operationNode;
  EXPECT_NEAR((grasp.lattice().restPositions.col(op) - grasp.graspPose().position).norm(), 0.0,
              1e-9);
}

TEST(Grasp, PullingTheSphereOutwardIsResistedInward) {
  const TriangleMesh sphere = makeSphere(45.0, 24);
  const MeshBvh bvh(sphere);
  Grasp grasp(bvh, GraspSettings{});
  const Eigen::Vector3d normal = Eigen::Vector3d(1, 1, 1).normalized();
  Pose tip;
  tip.position = 46.0 * normal;
  ASSERT_EQ(grasp.begin(tip).status, GraspStatus::Started);
  Wrench w;
  for (int tick = 1; tick <= 500; ++tick) {
    Pose p = tip;
    p.position += (5.0 * tick / 500.0) * normal;
    w = grasp.step(p);
  }
  EXPECT_LT(w.force.dot(normal), -10.0);
  EXPECT_GT(-w.force.dot(normal), 0.95 * w.force.norm());
}

TEST(Grasp, NonFinitePoseIsSkippedAndTheGraspCarriesOn) {
  test::CubeTopScene scene;
  Wrench before;
  for (int tick = 1; tick <= 200; ++tick)
    before = scene.grasp.step(scene.moved({0, 0, 3.0 * tick / 200.0}));
  const Eigen::Matrix3Xd held = scene.grasp.solver().positions();
  Pose bad = scene.moved({0, 0, 3.0});
  bad.position.x() = std::numeric_limits<double>::quiet_NaN();
  const Wrench none = scene.grasp.step(bad);
  EXPECT_EQ(scene.grasp.lastStepStatus(), StepStatus::BadInput);
  EXPECT_EQ(none.force.norm(), 0.0);
  EXPECT_EQ((scene.grasp.solver().positions() - held).cwiseAbs().maxCoeff(), 0.0);
  const Wrench after = scene.grasp.step(scene.moved({0, 0, 3.0}));
  EXPECT_EQ(scene.grasp.lastStepStatus(), StepStatus::Ok);
  EXPECT_TRUE(after.force.allFinite());
  EXPECT_NEAR(after.force.z(), before.force.z(), 0.05 * std::abs(before.force.z()));
}

TEST(Grasp, TheWholeSphereInsideTheRegionIsAnchoredOnItsFarSide) {
  const TriangleMesh sphere = makeSphere(45.0, 16);
  const MeshBvh bvh(sphere);
  GraspSettings settings;
  settings.lattice.cellSize_mm = 25.0;  // 8 x 25 mm around the top holds the whole sphere
  settings.lattice.cells = 8;
  Grasp grasp(bvh, settings);
  Pose tip;
  tip.position = Eigen::Vector3d(0, 0, 45.5);
  const GraspStart start = grasp.begin(tip);
  ASSERT_EQ(start.status, GraspStatus::Started);
  EXPECT_EQ(start.build.status, BuildStatus::WholeObject);
  ASSERT_GT(grasp.lattice().fixedCount(), 0);
  for (int node = 0; node < grasp.lattice().nodeCount(); ++node) {
    if (!grasp.lattice().fixed[node]) continue;
    EXPECT_LT(grasp.lattice().restPositions(2, node), -20.0);
  }
}

}  // namespace
}  // namespace palpa::core
