#include "palpa/core/surface_follower.h"

#include <chrono>
#include <utility>

namespace palpa::core {
namespace {

// How long the thread sleeps when no new lattice state has arrived: a quarter of a 60 Hz
// frame keeps the latency low without spinning a core.
constexpr std::chrono::microseconds kIdle(4000);

}  // namespace

SurfaceFollower::SurfaceFollower(TriangleMesh organ, Interpolant interpolant)
    : m_surface(std::move(organ)), m_interpolant(interpolant) {}

SurfaceFollower::~SurfaceFollower() {
  stop();
}

FollowStatus SurfaceFollower::follow(const LatticeSnapshot& snapshot, const Lattice& lattice,
                                     std::span<const int> marked, ParallelFor* pool) {
  if (snapshot.graspId == 0) {
    rest();
    return FollowStatus::Rest;
  }
  // The snapshot must be of this lattice: update() reads `nodes` columns of it.
  if (snapshot.nodes != lattice.nodeCount() || snapshot.positions.cols() < snapshot.nodes) {
    return FollowStatus::Refused;
  }
  FollowStatus status = FollowStatus::Moved;
  if (snapshot.graspId != m_graspId) {
    m_attach = m_surface.attach(lattice, marked, m_interpolant);
    m_graspId = snapshot.graspId;
    status = FollowStatus::Attached;
  }
  m_surface.update(snapshot, pool);
  return status;
}

FollowStatus SurfaceFollower::follow(const LatticeSnapshot& snapshot, const FollowedGrasp& grasp,
                                     ParallelFor* pool) {
  if (snapshot.graspId != 0 && (grasp.lattice == nullptr || grasp.graspId != snapshot.graspId)) {
    return FollowStatus::Refused;
  }
  if (snapshot.graspId == 0) {
    rest();
    return FollowStatus::Rest;
  }
  return follow(snapshot, *grasp.lattice, grasp.marked, pool);
}

void SurfaceFollower::rest() {
  if (m_graspId == 0) return;
  m_surface.rest();
  m_graspId = 0;
  m_attach = {};
}

void SurfaceFollower::adoptCurrentShape() {
  m_surface.adoptCurrentShape();
  m_graspId = 0;
  m_attach = {};
}

void SurfaceFollower::start(TripleBuffer<LatticeSnapshot>& snapshots, GraspSource grasps, bool busy,
                            int threads) {
  if (m_running.exchange(true)) return;
  m_pool = std::make_unique<ParallelFor>(threads);
  for (int i = 0; i < 3; ++i) {
    SurfaceFrame& frame = m_frames.slot(i);
    frame.positions = positions();
    frame.normals = normals();
    frame.triangles = mesh().triangles();
    frame.graspId = m_graspId;
  }
  m_thread = std::thread(
      [this, &snapshots, grasps = std::move(grasps), busy] { run(snapshots, grasps, busy); });
}

void SurfaceFollower::stop() {
  if (!m_running.exchange(false)) return;
  m_thread.join();
  m_pool.reset();
}

void SurfaceFollower::run(TripleBuffer<LatticeSnapshot>& snapshots, const GraspSource& grasps,
                          bool busy) {
  FollowedGrasp grasp;
  std::uint64_t published = m_graspId;  // the grasp of the last frame
  while (m_running.load(std::memory_order_relaxed)) {
    const bool fresh = snapshots.take();
    const LatticeSnapshot& snapshot = snapshots.front();
    if (fresh && snapshot.graspId != 0 && snapshot.graspId != grasp.graspId) grasp = grasps();
    const FollowStatus status =
        fresh || busy ? follow(snapshot, grasp, m_pool.get()) : FollowStatus::Refused;
    const bool moved = status == FollowStatus::Attached || status == FollowStatus::Moved;
    // A frame for every move, and one when the organ comes back to rest.
    if (moved || (status == FollowStatus::Rest && published != 0)) {
      publish(snapshot.tick);
      published = m_graspId;
      if (moved) m_updates.fetch_add(1, std::memory_order_relaxed);
    } else if (busy) {
      std::this_thread::yield();
    } else {
      std::this_thread::sleep_for(kIdle);
    }
  }
}

void SurfaceFollower::publish(std::uint64_t tick) {
  SurfaceFrame& frame = m_frames.back();
  frame.positions = positions();
  frame.normals = normals();
  // The topology changes only at an attach, so a slot already holding this grasp keeps it.
  if (frame.graspId != m_graspId || frame.triangles.cols() != mesh().triangleCount()) {
    frame.triangles = mesh().triangles();
  }
  frame.tick = tick;
  frame.graspId = m_graspId;
  m_frames.publish();
}

}  // namespace palpa::core
