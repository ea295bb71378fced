#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <thread>

#include "palpa/core/lattice_snapshot.h"
#include "palpa/core/parallel_for.h"
#include "palpa/core/surface_model.h"
#include "palpa/core/triple_buffer.h"

namespace palpa::core {

// One frame of the deformed surface for the renderer.
struct SurfaceFrame {
  Eigen::Matrix3Xd positions;  // 3 x #vertices [mm]
  Eigen::Matrix3Xd normals;    // 3 x #vertices, unit
  std::uint64_t tick = 0;      // the servo tick of the lattice state it shows
};

// The visual-rate thread of the data flow "lattice state -> (triple buffer) -> Coons -> VTK":
// it takes the newest snapshot that the servo loop published, moves the surface on all
// cores, and publishes the result as a frame. The servo loop only ever writes its own slot
// and swaps an index, so nothing here can block it. Attach the surface before start() and
// stop() before attaching it again (the vertex count changes with the subdivision).
class SurfaceFollower {
 public:
  SurfaceFollower(SurfaceModel& surface, TripleBuffer<LatticeSnapshot>& snapshots, int threads = 2);
  ~SurfaceFollower();
  SurfaceFollower(const SurfaceFollower&) = delete;
  SurfaceFollower& operator=(const SurfaceFollower&) = delete;

  void start();
  void stop();
  TripleBuffer<SurfaceFrame>& frames() noexcept { return m_frames; }
  std::uint64_t updates() const noexcept { return m_updates.load(std::memory_order_relaxed); }

 private:
  void run();

  SurfaceModel& m_surface;
  TripleBuffer<LatticeSnapshot>& m_snapshots;
  TripleBuffer<SurfaceFrame> m_frames;
  ParallelFor m_pool;
  std::thread m_thread;
  std::atomic<bool> m_running{false};
  std::atomic<std::uint64_t> m_updates{0};
};

}  // namespace palpa::core
