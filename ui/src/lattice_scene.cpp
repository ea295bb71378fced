#include "palpa/ui/lattice_scene.h"

namespace palpa::ui {

LatticeScene::LatticeScene(OrganView& view, const core::TriangleMesh& mesh,
                           core::Interpolant interpolant)
    : m_view(view), m_mesh(mesh), m_interpolant(interpolant) {
  const core::SurfaceModel rest(m_mesh);
  m_restNormals = rest.normals();
  showRest();
}

void LatticeScene::showRest() {
  if (m_atRest) return;
  m_surface.reset();
  m_grasp = 0;
  m_view.setSurface(m_mesh, m_mesh.positions(), m_restNormals);
  m_view.setLattice(nullptr);
  m_atRest = true;
}

void LatticeScene::show(const core::LatticeSnapshot& snapshot, const core::Lattice& lattice,
                        std::span<const int> marked) {
  if (snapshot.graspId == 0 || snapshot.nodes != lattice.nodeCount()) {
    showRest();
    return;
  }
  if (snapshot.graspId != m_grasp || m_surface == nullptr) {
    m_surface = std::make_unique<core::SurfaceModel>(m_mesh);
    m_surface->attach(lattice, marked, m_interpolant);
    m_overlay = makeLatticeOverlay(lattice);
    m_view.setSurface(m_surface->mesh(), m_surface->positions(), m_surface->normals());
    m_view.setLattice(&m_overlay);
    m_grasp = snapshot.graspId;
    m_atRest = false;
  }
  m_surface->update(snapshot);
  m_view.moveSurface(m_surface->positions(), m_surface->normals());
  m_view.moveLattice(snapshot.positions, snapshot.nodes);
}

}  // namespace palpa::ui
