#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <span>

#include "palpa/core/hermite.h"
#include "palpa/core/lattice.h"
#include "palpa/core/lattice_snapshot.h"
#include "palpa/core/surface_model.h"
#include "palpa/core/triangle_mesh.h"
#include "palpa/ui/organ_view.h"

namespace palpa::ui {

// Puts a lattice state on the view: the organ surface follows the lattice by the per-cell
// interpolation (Coons by default), the overlay shows the lattice. A new grasp (graspId)
// attaches a fresh copy of the organ, so the surface of one grasp never carries into the next
// and a review can seek backwards. UI thread only.
class LatticeScene {
 public:
  LatticeScene(OrganView& view, const core::TriangleMesh& mesh,
               core::Interpolant interpolant = core::Interpolant::Coons);
  // The organ at rest, without a lattice.
  void showRest();
  // Lattice state `snapshot` of the grasp whose lattice and region's triangles are given.
  void show(const core::LatticeSnapshot& snapshot, const core::Lattice& lattice,
            std::span<const int> marked);
  std::uint64_t graspId() const noexcept { return m_grasp; }
  // The attached surface (null at rest): its positions are what the view shows.
  const core::SurfaceModel* surface() const noexcept { return m_surface.get(); }

 private:
  OrganView& m_view;
  core::TriangleMesh m_mesh;
  Eigen::Matrix3Xd m_restNormals;  // 3 x #vertices of the organ at rest
  core::Interpolant m_interpolant;
  std::unique_ptr<core::SurfaceModel> m_surface;
  LatticeOverlay m_overlay;
  std::uint64_t m_grasp = 0;
  bool m_atRest = false;
};

}  // namespace palpa::ui
