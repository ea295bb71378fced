#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <thread>

#include "palpa/core/hermite.h"
#include "palpa/core/lattice.h"
#include "palpa/core/lattice_snapshot.h"
#include "palpa/core/parallel_for.h"
#include "palpa/core/surface_model.h"
#include "palpa/core/triangle_mesh.h"
#include "palpa/core/triple_buffer.h"

namespace palpa::core {

// What the surface follows during one grasp: its lattice and the region's triangles (ids into
// the organ at rest). `owner` keeps both alive while a thread follows them.
struct FollowedGrasp {
  std::uint64_t graspId = 0;  // 0: none
  const Lattice* lattice = nullptr;
  std::span<const int> marked;
  std::shared_ptr<const void> owner;
};

enum class FollowStatus {
  Rest,      // the snapshot holds no grasp: the organ at rest
  Attached,  // a new grasp: attached to its lattice (the mesh changed), then moved
  Moved,     // the grasp already attached: moved
  Refused,   // the snapshot is not of the given lattice (node count or grasp id): unchanged
};

// One frame of the deformed surface for a renderer on another thread.
struct SurfaceFrame {
  Eigen::Matrix3Xd positions;  // 3 x #vertices [mm]
  Eigen::Matrix3Xd normals;    // 3 x #vertices, unit
  Eigen::Matrix3Xi triangles;  // 3 x #triangles: the subdivided topology of the grasp
  std::uint64_t tick = 0;      // the servo tick of the lattice state it shows
  std::uint64_t graspId = 0;   // 0: the organ at rest
};

// The one component that makes the organ surface follow the lattice ("lattice state ->
// Coons -> surface"), for the trainer, review, simulate, the bench and servo-check. It owns
// the organ's rest copy (in its SurfaceModel) and attaches a grasp from it when a snapshot's
// graspId is new, so no grasp's subdivision or shape carries into the next; a snapshot whose
// node count is not the lattice's is refused rather than read out of bounds.
//
// Called on one thread (follow), or run on a thread of its own (start): that thread takes
// the newest snapshot the servo loop published, moves the surface on a two-thread pool and
// publishes it as a frame. The servo loop only ever writes its own slot and swaps an index,
// so nothing here can block it. While the thread runs, only frames() and updates() may be
// called.
class SurfaceFollower {
 public:
  // The newest grasp whose lattice is built (its graspId may lag the snapshots' by a tick).
  using GraspSource = std::function<FollowedGrasp()>;

  explicit SurfaceFollower(TriangleMesh organ, Interpolant interpolant = Interpolant::Coons);
  ~SurfaceFollower();
  SurfaceFollower(const SurfaceFollower&) = delete;
  SurfaceFollower& operator=(const SurfaceFollower&) = delete;

  // The surface for `snapshot` of the grasp whose lattice and marked triangles are given
  // (set-up work that allocates at a new graspId; on the pool's threads when given).
  FollowStatus follow(const LatticeSnapshot& snapshot, const Lattice& lattice,
                      std::span<const int> marked, ParallelFor* pool = nullptr);
  FollowStatus follow(const LatticeSnapshot& snapshot, const FollowedGrasp& grasp,
                      ParallelFor* pool = nullptr);
  // The organ at rest, attached to nothing.
  void rest();
  // Plastic release: the current shape becomes the organ at rest for the next grasps.
  void adoptCurrentShape();

  const SurfaceModel& surface() const noexcept { return m_surface; }
  const TriangleMesh& mesh() const noexcept { return m_surface.mesh(); }
  const Eigen::Matrix3Xd& positions() const noexcept { return m_surface.positions(); }
  const Eigen::Matrix3Xd& normals() const noexcept { return m_surface.normals(); }
  std::uint64_t graspId() const noexcept { return m_graspId; }  // 0 at rest
  // The last attach's figures (moved vertices, subdivision).
  const SurfaceAttach& lastAttach() const noexcept { return m_attach; }

  // Runs the follower on its own thread until stop(), following `snapshots` with the grasps
  // `grasps` gives. Idle, it waits a quarter of a 60 Hz frame for a new snapshot; `busy`, it
  // moves the surface again at once, as fast as it can (a load for the benches).
  void start(TripleBuffer<LatticeSnapshot>& snapshots, GraspSource grasps, bool busy = false,
             int threads = 2);
  void stop();
  TripleBuffer<SurfaceFrame>& frames() noexcept { return m_frames; }
  // Surface updates (attached or moved) on the thread so far.
  std::uint64_t updates() const noexcept { return m_updates.load(std::memory_order_relaxed); }

 private:
  void run(TripleBuffer<LatticeSnapshot>& snapshots, const GraspSource& grasps, bool busy);
  void publish(std::uint64_t tick);

  SurfaceModel m_surface;
  Interpolant m_interpolant;
  std::uint64_t m_graspId = 0;
  SurfaceAttach m_attach;
  TripleBuffer<SurfaceFrame> m_frames;
  std::unique_ptr<ParallelFor> m_pool;
  std::thread m_thread;
  std::atomic<bool> m_running{false};
  std::atomic<std::uint64_t> m_updates{0};
};

}  // namespace palpa::core
