#include "palpa/core/surface_follower.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "palpa/core/grasp.h"
#include "palpa/core/procedural_shapes.h"

namespace palpa::core {
namespace {

// A grasp of the organ 1 mm above `at`, pulled `pull_mm` up over `ticks` ms.
struct PulledGrasp {
  PulledGrasp(const MeshBvh& bvh, const Eigen::Vector3d& at, int cells = 6) {
    GraspSettings settings;
    settings.lattice.cells = cells;
    grasp = std::make_unique<Grasp>(bvh, settings);
    tip.position = at;
    start = grasp->begin(tip);
  }
  // The lattice state after `tick` of a pull of `pull_mm` over `ticks` ms, as grasp `id`.
  LatticeSnapshot step(int tick, int ticks, double pull_mm, std::uint64_t id) {
    Pose p = tip;
    p.position.z() += pull_mm * std::min(tick, ticks) / ticks;
    grasp->step(p);
    LatticeSnapshot snapshot;
    grasp->snapshot(snapshot);
    snapshot.graspId = id;
    snapshot.tick = static_cast<std::uint64_t>(tick);
    return snapshot;
  }
  LatticeSnapshot pull(double pull_mm, std::uint64_t id, int ticks = 300) {
    LatticeSnapshot last;
    for (int tick = 1; tick <= ticks + 200; ++tick) last = step(tick, ticks, pull_mm, id);
    return last;
  }

  std::unique_ptr<Grasp> grasp;
  Pose tip;
  GraspStart start;
};

double largestChange(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

TEST(SurfaceFollower, AttachesAtANewGraspIdFromTheOrganAtRest) {
  // The cube of 50 mm triangles, which every grasp subdivides: the second grasp must see the
  // cube as its BVH knows it, not the first grasp's subdivided and pulled mesh.
  const TriangleMesh cube = makeCube(100.0, 2);
  const MeshBvh bvh(cube);
  const double top = cube.bounds().max().z() + 1.0;
  SurfaceFollower follower(cube);
  PulledGrasp first(bvh, Eigen::Vector3d(0, 0, top), 4);
  ASSERT_EQ(first.start.status, GraspStatus::Started);
  const Lattice& lattice = first.grasp->lattice();
  EXPECT_EQ(follower.follow(first.step(1, 300, 8.0, 7), lattice, first.start.build.marked),
            FollowStatus::Attached);
  EXPECT_GT(follower.lastAttach().subdividedTriangles, 50);
  EXPECT_GT(follower.mesh().vertexCount(), cube.vertexCount());
  EXPECT_EQ(follower.follow(first.pull(8.0, 7), lattice, first.start.build.marked),
            FollowStatus::Moved);
  EXPECT_EQ(follower.graspId(), 7u);
  EXPECT_GT(largestChange(follower.positions(), follower.mesh().positions()), 5.0);

  // No grasp: the cube itself again.
  EXPECT_EQ(follower.follow(LatticeSnapshot{}, lattice, first.start.build.marked),
            FollowStatus::Rest);
  EXPECT_EQ(follower.graspId(), 0u);
  EXPECT_EQ(follower.mesh().vertexCount(), cube.vertexCount());
  EXPECT_EQ(largestChange(follower.positions(), cube.positions()), 0.0);

  // The next grasp, overlapping the first, straight after it (no rest snapshot between).
  follower.follow(first.pull(8.0, 7), lattice, first.start.build.marked);
  PulledGrasp second(bvh, Eigen::Vector3d(18, 12, top), 4);
  const LatticeSnapshot pulled = second.pull(8.0, 8);
  EXPECT_EQ(follower.follow(pulled, second.grasp->lattice(), second.start.build.marked),
            FollowStatus::Attached);
  SurfaceFollower alone(cube);
  alone.follow(pulled, second.grasp->lattice(), second.start.build.marked);
  ASSERT_EQ(follower.mesh().vertexCount(), alone.mesh().vertexCount());
  EXPECT_TRUE(follower.mesh().triangles() == alone.mesh().triangles());
  EXPECT_EQ(largestChange(follower.positions(), alone.positions()), 0.0);
  EXPECT_EQ(largestChange(follower.normals(), alone.normals()), 0.0);
}

TEST(SurfaceFollower, RefusesASnapshotThatIsNotOfTheLattice) {
  const TriangleMesh sphere = makeSphere(45.0, 24);
  const MeshBvh bvh(sphere);
  PulledGrasp g(bvh, Eigen::Vector3d(0, 0, 46));
  ASSERT_EQ(g.start.status, GraspStatus::Started);
  const Lattice& lattice = g.grasp->lattice();
  const std::span<const int> marked = g.start.build.marked;
  SurfaceFollower follower(sphere);
  const LatticeSnapshot pulled = g.pull(10.0, 1);
  ASSERT_EQ(follower.follow(pulled, lattice, marked), FollowStatus::Attached);
  const Eigen::Matrix3Xd shown = follower.positions();

  // A slot sized for a larger lattice, holding one with more nodes than this.
  LatticeSnapshot other = pulled;
  other.positions.conservativeResize(3, lattice.nodeCount() + 40);
  other.positions.rightCols(40).setConstant(1e3);
  other.nodes = lattice.nodeCount() + 40;
  other.positions.leftCols(lattice.nodeCount()).array() += 5.0;
  EXPECT_EQ(follower.follow(other, lattice, marked), FollowStatus::Refused);
  // A node count that the slot's columns do not hold.
  LatticeSnapshot cut = pulled;
  cut.positions.conservativeResize(3, lattice.nodeCount() - 1);
  EXPECT_EQ(follower.follow(cut, lattice, marked), FollowStatus::Refused);
  // A grasp that is not the snapshot's (the builder's model lags a tick behind).
  const FollowedGrasp older{2, &lattice, marked, nullptr};
  EXPECT_EQ(follower.follow(pulled, older), FollowStatus::Refused);
  EXPECT_EQ(follower.follow(pulled, FollowedGrasp{}), FollowStatus::Refused);
  EXPECT_EQ(largestChange(follower.positions(), shown), 0.0);
  EXPECT_EQ(follower.graspId(), 1u);
  // The same snapshot with its own grasp is shown as before.
  EXPECT_EQ(follower.follow(pulled, FollowedGrasp{1, &lattice, marked, nullptr}),
            FollowStatus::Moved);
  EXPECT_EQ(largestChange(follower.positions(), shown), 0.0);
}

TEST(SurfaceFollower, FollowsAOneKilohertzProducerOnItsOwnThread) {
  const TriangleMesh sphere = makeSphere(45.0, 48);
  const MeshBvh bvh(sphere);
  PulledGrasp g(bvh, Eigen::Vector3d(0, 0, 46));
  ASSERT_EQ(g.start.status, GraspStatus::Started);
  const FollowedGrasp followed{1, &g.grasp->lattice(), g.start.build.marked, nullptr};
  TripleBuffer<LatticeSnapshot> snapshots;
  for (int i = 0; i < 3; ++i) snapshots.slot(i).positions = g.grasp->lattice().restPositions;

  SurfaceFollower follower(sphere);
  follower.start(snapshots, [&] { return followed; });
  // The producer: 400 ticks at 1 kHz, pulling 10 mm, publishing every tick.
  auto next = std::chrono::steady_clock::now();
  const int ticks = 400;
  for (int tick = 1; tick <= ticks; ++tick) {
    // Publishing is a copy into the producer's own slot and an index swap: it cannot wait
    // for the follower (TripleBuffer's tests), so no wall-clock bound is asserted here.
    snapshots.back() = g.step(tick, ticks, 10.0, 1);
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

  // The last frame is what following the final lattice state directly gives.
  const SurfaceFrame& frame = follower.frames().front();
  EXPECT_EQ(frame.graspId, 1u);
  SurfaceFollower reference(sphere);
  LatticeSnapshot last;
  g.grasp->snapshot(last);
  last.graspId = 1;
  ASSERT_EQ(reference.follow(last, followed), FollowStatus::Attached);
  EXPECT_TRUE(frame.triangles == reference.mesh().triangles());
  EXPECT_EQ(largestChange(frame.positions, reference.positions()), 0.0);
  EXPECT_EQ(largestChange(frame.normals, reference.normals()), 0.0);
  EXPECT_GT(largestChange(reference.positions(), reference.mesh().positions()), 8.0);
}

}  // namespace
}  // namespace palpa::core
