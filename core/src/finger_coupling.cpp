#include "palpa/core/finger_coupling.h"

#include <cmath>

namespace palpa::core {

double couplingStiffness(double r, double r0, double alpha, double cellVolume) noexcept {
  if (!(r <= r0) || !(r0 > 0.0)) return 0.0;
  return 0.5 * alpha * cellVolume * (std::cos(M_PI * r / r0) + 1.0);
}

FingerCoupling::FingerCoupling(const Lattice& lattice, const Pose& graspPose, double r0,
                               double alpha)
    : m_graspPose(graspPose) {
  const double volume = std::pow(lattice.grid.cellSize, 3);
  std::vector<Eigen::Vector3d> offsets;
  for (int node = 0; node < lattice.nodeCount(); ++node) {
    if (node == lattice.operationNode) continue;
    const Eigen::Vector3d offset = lattice.restPositions.col(node) - graspPose.position;
    const double h = couplingStiffness(offset.norm(), r0, alpha, volume);
    if (h <= 0.0) continue;
    m_nodes.push_back(node);
    m_stiffness.push_back(h);
    offsets.push_back(graspPose.orientation.conjugate() * offset);
  }
  m_offsets.resize(3, static_cast<Eigen::Index>(offsets.size()));
  for (size_t c = 0; c < offsets.size(); ++c) m_offsets.col(c) = offsets[c];
}

void FingerCoupling::anchors(const Pose& finger, Eigen::Matrix3Xd& out) const noexcept {
  const Eigen::Matrix3d rotation = finger.orientation.toRotationMatrix();
  for (Eigen::Index c = 0; c < m_offsets.cols(); ++c) {
    out.col(c) = finger.position + rotation * m_offsets.col(c);
  }
}

Wrench FingerCoupling::wrench(const Pose& finger, const Eigen::Matrix3Xd& anchors,
                              const Eigen::Matrix3Xd& positions,
                              const Eigen::Vector3d& operationNodeForce) const noexcept {
  Wrench w;
  w.force = operationNodeForce;
  for (size_t c = 0; c < m_nodes.size(); ++c) {
    const Eigen::Vector3d pull = m_stiffness[c] * (positions.col(m_nodes[c]) - anchors.col(c));
    w.force += pull;
    w.torque += (anchors.col(c) - finger.position).cross(pull);
  }
  return w;
}

}  // namespace palpa::core
