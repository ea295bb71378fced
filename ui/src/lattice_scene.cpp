#include "palpa/ui/lattice_scene.h"

namespace palpa::ui {

LatticeScene::LatticeScene(OrganView& view, const core::TriangleMesh& mesh,
                           core::Interpolant interpolant)
    : m_view(view), m_follower(mesh, interpolant) {
  showRest();
}

void LatticeScene::showRest() {
  if (m_atRest) return;
  m_follower.rest();
  m_view.setSurface(m_follower.mesh(), m_follower.positions(), m_follower.normals());
  m_view.setLattice(nullptr);
  m_atRest = true;
}

void LatticeScene::show(const core::LatticeSnapshot& snapshot, const core::Lattice& lattice,
                        std::span<const int> marked) {
  switch (m_follower.follow(snapshot, lattice, marked)) {
    case core::FollowStatus::Rest:
    case core::FollowStatus::Refused:
      showRest();
      return;
    case core::FollowStatus::Attached:
      // A new topology (the subdivision) and a new lattice to draw.
      m_overlay = makeLatticeOverlay(lattice);
      m_view.setSurface(m_follower.mesh(), m_follower.positions(), m_follower.normals());
      m_view.setLattice(&m_overlay);
      m_atRest = false;
      break;
    case core::FollowStatus::Moved:
      m_view.moveSurface(m_follower.positions(), m_follower.normals());
      break;
  }
  m_view.moveLattice(snapshot.positions, snapshot.nodes);
}

}  // namespace palpa::ui
