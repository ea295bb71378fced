#include "palpa/core/surface_follower.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "palpa/core/grasp.h"
#include "palpa/core/procedural_shapes.h"

namespace palpa::core {
namespace {

TEST(SurfaceFollower, FollowsAOneKilohertzProducerWithoutHoldingItUp) {
  const TriangleMesh sphere = makeSphere(45.0, 48);
  const MeshBvh bvh(sphere);
  GraspSettings settings;
  settings.lattice.cells = 6;
  Grasp grasp(bvh, settings);
  Pose tip;
  tip.position = Eigen::Vector3d(0, 0, 46);
  const GraspStart start = grasp.begin(tip);
  ASSERT_EQ(start.status, GraspStatus::Started);
  SurfaceModel surface(sphere);
  surface.attach(grasp.lattice(), start.build.marked, Interpolant::Coons);
  TripleBuffer<LatticeSnapshot> snapshots;
  for (int i = 0; i < 3; ++i) snapshots.slot(i).positions = grasp.lattice().restPositions;

  SurfaceFollower follower(surface, snapshots, 2);
  follower.start();
  // The producer: 400 ticks at 1 kHz, pulling 10 mm, publishing every tick.
  auto next = std::chrono::steady_clock::now();
  const int ticks = 400;
  for (int tick = 1; tick <= ticks; ++tick) {
    Pose p = tip;
    p.position.z() += 10.0 * tick / ticks;
    grasp.step(p);
    // Publishing is a copy into the producer's own slot and an index swap: it cannot wait
    // for the follower (TripleBuffer's tests), so no wall-clock bound is asserted here.
    grasp.snapshot(snapshots.back());
    snapshots.back().tick = static_cast<std::uint64_t>(tick);
    snapshots.publish();
    next += std::chrono::milliseconds(1);
    std::this_thread::sleep_until(next);
  }
  // Let the follower catch up with the last state, then stop it.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  std::uint64_t shown = 0;
  while (shown != static_cast<std::uint64_t>(ticks) &&
         std::chrono::steady_clock::now() < deadline) {
    if (follower.frames().take()) shown = follower.frames().front().tick;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  follower.stop();
  EXPECT_EQ(shown, static_cast<std::uint64_t>(ticks));
  EXPECT_GT(follower.updates(), 10u);

  // The last frame is what a direct update from the final lattice state gives.
  SurfaceModel reference(sphere);
  reference.attach(grasp.lattice(), start.build.marked, Interpolant::Coons);
  LatticeSnapshot last;
  last.positions = grasp.lattice().restPositions;
  grasp.snapshot(last);
  reference.update(last);
  EXPECT_LT((follower.frames().front().positions - reference.positions()).cwiseAbs().maxCoeff(),
            1e-12);
  EXPECT_GT((reference.positions() - reference.mesh().positions()).cwiseAbs().maxCoeff(), 8.0);
}

}  // namespace
}  // namespace palpa::core
