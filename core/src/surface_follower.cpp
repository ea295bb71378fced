#include "palpa/core/surface_follower.h"

#include <chrono>

namespace palpa::core {
namespace {

// How long the thread sleeps when no new lattice state has arrived: a quarter of a 60 Hz
// frame keeps the latency low without spinning a core.
constexpr std::chrono::microseconds kIdle(4000);

}  // namespace

SurfaceFollower::SurfaceFollower(SurfaceModel& surface, TripleBuffer<LatticeSnapshot>& snapshots,
                                 int threads)
    : m_surface(surface), m_snapshots(snapshots), m_pool(threads) {}

SurfaceFollower::~SurfaceFollower() {
  stop();
}

void SurfaceFollower::start() {
  if (m_running.exchange(true)) return;
  for (int i = 0; i < 3; ++i) {
    m_frames.slot(i).positions = m_surface.positions();
    m_frames.slot(i).normals = m_surface.normals();
  }
  m_thread = std::thread([this] { run(); });
}

void SurfaceFollower::stop() {
  if (!m_running.exchange(false)) return;
  m_thread.join();
}

void SurfaceFollower::run() {
  while (m_running.load(std::memory_order_relaxed)) {
    if (!m_snapshots.take()) {
      std::this_thread::sleep_for(kIdle);
      continue;
    }
    const LatticeSnapshot& snapshot = m_snapshots.front();
    m_surface.update(snapshot, &m_pool);
    SurfaceFrame& frame = m_frames.back();
    frame.positions = m_surface.positions();
    frame.normals = m_surface.normals();
    frame.tick = snapshot.tick;
    m_frames.publish();
    m_updates.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace palpa::core
