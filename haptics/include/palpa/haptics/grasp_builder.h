#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "palpa/core/grasp.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/core/spsc_ring.h"

namespace palpa::haptics {

struct BuildRequest {
  std::uint64_t id = 0;
  core::Pose tip;  // the grasp looks for the surface nearest this
  // Where the lattice's grids are laid (Grasp::begin's gridAnchor); NaN: at the grasp point.
  Eigen::Vector3d gridAnchor = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
};

struct BuildResult {
  std::uint64_t id = 0;
  core::Grasp* grasp = nullptr;  // owned by whoever takes it; null when the grasp failed
  core::GraspStatus status = core::GraspStatus::NoContact;
  double distance_mm = 0.0;
  double build_ms = 0.0;
};

// What the render side needs to attach the surface to a grasp's lattice.
struct GraspModel {
  std::uint64_t id = 0;
  core::Lattice lattice;
  std::vector<int> marked;  // the surface triangles in the region
};

// Builds grasps (the walk, the lattice, the solver: set-up work that allocates) off the servo
// thread and hands them over through lock-free rings, so that a grasp start never stalls the
// loop. Inline, the same build runs on the calling thread instead (offline runs, where
// reproducibility matters more than the wall clock). Spent grasps come back to be freed here,
// so the servo thread never calls the allocator either way.
class GraspBuilder {
 public:
  GraspBuilder(const core::MeshBvh& bvh, const core::GraspSettings& settings, bool beside);
  ~GraspBuilder();
  GraspBuilder(const GraspBuilder&) = delete;
  GraspBuilder& operator=(const GraspBuilder&) = delete;

  bool beside() const noexcept { return m_beside; }
  // Servo side, beside: queue a build; false if the queue is full.
  bool request(const BuildRequest& request) noexcept;
  // Servo side, beside: a finished build, if there is one.
  bool take(BuildResult& out) noexcept;
  // Inline: build now on this thread.
  BuildResult buildNow(const BuildRequest& request);
  // Servo side: a grasp that is done with; freed on the builder's thread (inline: now).
  void retire(core::Grasp* grasp) noexcept;

  // Render side: the newest built grasp's model (null before the first); takes a lock, so
  // never call it from the servo thread.
  std::shared_ptr<const GraspModel> latestModel() const;

 private:
  BuildResult build(const BuildRequest& request);
  void run();
  void freeRetired() noexcept;

  const core::MeshBvh& m_bvh;
  core::GraspSettings m_settings;
  bool m_beside;
  core::SpscRing<BuildRequest> m_requests{16};
  core::SpscRing<BuildResult> m_results{16};
  core::SpscRing<core::Grasp*> m_retired{64};
  std::atomic<std::uint32_t> m_wake{0};  // bumped (and notified) by the servo side
  std::atomic<bool> m_stop{false};
  mutable std::mutex m_modelMutex;  // between the builder and the render side only
  std::shared_ptr<const GraspModel> m_model;
  std::thread m_thread;
};

}  // namespace palpa::haptics
