#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>

#include "palpa/core/hermite.h"
#include "palpa/core/lattice.h"
#include "palpa/core/lattice_snapshot.h"
#include "palpa/core/surface_follower.h"
#include "palpa/core/triangle_mesh.h"
#include "palpa/ui/bruise.h"
#include "palpa/ui/organ_view.h"

namespace palpa::ui {

// Puts a lattice state on the view: core::SurfaceFollower moves the organ surface (a fresh
// attach from the organ at rest at each new graspId, so the surface of one grasp never
// carries into the next and a review can seek backwards); this only hands its output to VTK
// and draws the lattice overlay. UI thread only.
class LatticeScene {
 public:
  LatticeScene(OrganView& view, const core::TriangleMesh& mesh,
               core::Interpolant interpolant = core::Interpolant::Coons);
  // The organ at rest, without a lattice.
  void showRest();
  // Lattice state `snapshot` of the grasp whose lattice and region's triangles are given.
  // A snapshot that is not of that lattice shows the organ at rest.
  void show(const core::LatticeSnapshot& snapshot, const core::Lattice& lattice,
            std::span<const int> marked);
  std::uint64_t graspId() const noexcept { return m_follower.graspId(); }
  // The attached surface (null at rest): its positions are what the view shows.
  const core::SurfaceModel* surface() const noexcept {
    return m_follower.graspId() != 0 ? &m_follower.surface() : nullptr;
  }
  // Where point p of the surface as shown lies on the organ at rest (restPointOf): where a
  // damage recorded at p is bruised.
  Eigen::Vector3d restPoint(const Eigen::Vector3d& p) const { return restPointOf(surface(), p); }

 private:
  OrganView& m_view;
  core::SurfaceFollower m_follower;
  LatticeOverlay m_overlay;
  bool m_atRest = false;
};

}  // namespace palpa::ui
